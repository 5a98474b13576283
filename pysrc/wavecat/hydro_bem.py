"""Build time: the heave radiation of each pontoon by a boundary-element solver, fitted for the time domain.

``python -m wavecat.hydro_bem`` (``make radiation``; needs the ``hydro`` extra, Capytaine) meshes each pontoon
of `pontoons` (a horizontal circular cylinder of radius R and length L) at the draft where its
buoyancy carries its weight (`wetted_mesh`: the wetted surface, the waterline a panel edge), solves
the heave radiation problems with Capytaine (with a lid on the waterplane against irregular
frequencies) at `OMEGA` (scaled to the pontoon's radius), extrapolates the infinite-frequency added
mass from two meshes (`A_INF_MESHES`), runs a refinement study (`refinement`: the table's mesh
against finer ones, printed and written beside the table), fits a state space to the memory
kernel (`wavecat.hydro.fit_radiation`) and writes the solver's tables and the fits into
`wavecat.hydro_coefficients`, which the library and the FMUs read. The solver runs here only, and
is imported only here: nothing at run time needs it.

The pontoons: ``model``, the gas spring's R = 0.25 m and L = 1.2 m (`GasSpringParams`) under Table
1's quarter vessel, (ms + mu) g; and each full-scale craft of `wavecat.craft.CRAFTS` (half a pontoon
under its quarter vessel's weight).
"""

from __future__ import annotations

import argparse
import math
import pprint
import time
from pathlib import Path

import numpy as np

__all__ = ["CRAFT_OMEGA", "N_ARC", "ASPECT", "REFINE", "A_INF_MESHES", "OMEGA", "ORDER", "compute", "main",
           "pontoons", "refinement", "richardson", "table_error", "wetted_mesh", "write_module"]  # fmt: skip

OMEGA = np.geomspace(0.3, 20.0, 28)
"""The frequencies solved for the model's pontoon (R = 0.25 m) [rad/s]: the encounter band of the seas
(wavecat.spectra at 1:5) and the pontoon mode (about 10-20 rad/s); above 20 rad/s the waves are
shorter than 4 panels."""
CRAFT_OMEGA = np.geomspace(0.2, 10.0, 28)
"""The frequencies solved for a full-scale craft's pontoon [rad/s]: from OMEGA sqrt(0.25 / R) at the
bottom (0.21 rad/s for the 12 m craft's R = 0.52 m) to 10 rad/s, which holds the encounter band of sea
states 3-5 at 30 kn and the floating pontoon's mode (about 6 rad/s). Above it the table of the 12 m
craft's long pontoon (L / R = 11.5) turned irregular at 12-14 rad/s on the clipped cylinder meshes the
tables used before (1052 and 2040 panels alike)."""
N_ARC = 32
"""Panels across the wetted arc of the table's mesh (`wetted_mesh`); the refinement study (`REFINE`) shows
its A(omega) and B(omega) within 1 % of the converged values (docs/seas.md, "The radiation tables")."""
ASPECT = 3.0
"""The panels of `wetted_mesh` are at most this many times as long (along the pontoon) as wide (around it)."""
LID_DEPTH = 0.2
"""The lid against irregular frequencies lies this share of the draft below the waterline, inside the hull. Just
below it (0.01 d) with Capytaine's default lid panels, the model pontoon's table at 12.5 rad/s (its first irregular
frequency, about 2.2 sqrt(g / R)) jumps between meshes (84 / 53 / 55 kg on 24 / 32 / 48 panels across the arc);
at 0.2 d it holds (54.7 / 54.7 / 54.6 kg)."""
REFINE = (16, 24, 32, 48)
"""Panels across the wetted arc of the refinement study's meshes."""
A_INF_MESHES = (24, 48)
"""The two meshes whose infinite-frequency added mass, without the lid, is extrapolated to the converged A_inf
(Richardson, first order: the study shows A_inf converging as 1 / n)."""
STUDY_OMEGA = (0.0, 0.5, 0.9)
"""Where the refinement study reads A and B: fractions of the way through the frequency table (its first
frequency, its middle, and near its top, where the damping peaks about the floating pontoon's mode)."""
ORDER = 3
"""Order of the fitted radiation state space: for the model's pontoon the lowest whose added mass and
damping are both within 5 % of the solver's over OMEGA, with well-damped poles (order 4 puts a pole
pair at 15 rad/s, damped 0.7 %, on a wiggle of the solver's table; on the converged table order 3 gives
4.3 % and 3.3 %). The 12 m craft's: 1.5 % (A) and 3.5 % (B) at order 3."""
TARGET = Path(__file__).resolve().parent / "hydro_coefficients.py"


def wetted_mesh(R: float, L: float, draft: float, n_arc: int, aspect: float = ASPECT):
    """The wetted surface of a horizontal circular cylinder floating at `draft`, the waterline a panel edge.

    The arc below the waterline in `n_arc` panels of equal angle, along the length in panels at most `aspect`
    times as long as wide, and each end cap (the circular segment) in columns under the arc's vertices, cut
    in rows of about the panels' width. Clipping a mesh of the whole cylinder at the waterline (Capytaine's
    ``immersed_part``) leaves cut panels whose sizes jump with the draft, and its added mass does not
    converge smoothly; this one does (`refinement`).
    """
    import capytaine as cpt

    zc = R - draft  # the axis above the waterline
    half = math.acos(max(-1.0, min(1.0, zc / R)))  # the wetted arc's half-angle from the bottom
    phi = np.linspace(-half, half, n_arc + 1)
    y, z = R * np.sin(phi), zc - R * np.cos(phi)
    z[0] = z[-1] = 0.0
    width = 2.0 * half * R / n_arc
    xs = np.linspace(-L / 2.0, L / 2.0, max(1, math.ceil(L / (aspect * width))) + 1)
    n_rows = max(1, math.ceil(draft / width))
    vertices: list[tuple[float, float, float]] = []

    def vertex(p):
        vertices.append(p)
        return len(vertices) - 1

    side = [[vertex((x, y[j], z[j])) for j in range(n_arc + 1)] for x in xs]
    faces = [[side[i][j], side[i + 1][j], side[i + 1][j + 1], side[i][j + 1]] for i in range(len(xs) - 1)
             for j in range(n_arc)]  # fmt: skip
    for x in (xs[0], xs[-1]):
        cols = [[vertex((x, y[j], zz)) for zz in np.linspace(0.0, z[j], n_rows + 1)] if 0 < j < n_arc
                else [vertex((x, y[j], 0.0))] * (n_rows + 1) for j in range(n_arc + 1)]  # fmt: skip
        faces += [[cols[j][k], cols[j][k + 1], cols[j + 1][k + 1], cols[j + 1][k]] for j in range(n_arc)
                  for k in range(n_rows)]  # fmt: skip
    V = np.array(vertices)
    kept = []
    for f in faces:  # each panel's normal out of the body, into the water; the collapsed corners dropped
        P = V[f]
        normal = np.cross(P[2] - P[0], P[3] - P[1])
        if np.linalg.norm(normal) < 1e-14 * R * R:
            continue
        c = P.mean(axis=0)
        on_cap = np.ptp(P[:, 0]) < 1e-12 * L
        out = np.array([np.sign(c[0]), 0.0, 0.0]) if on_cap else np.array([0.0, c[1], c[2] - zc])
        kept.append(f if normal @ out > 0 else f[::-1])
    return cpt.Mesh(V, np.array(kept), name="wetted")


def _solve(R, L, draft, rho, n_arc, omegas, lid: bool = True):
    """Heave A and B [kg, N s/m] of the mesh with `n_arc` panels across the arc at `omegas` (math.inf allowed)."""
    import capytaine as cpt

    hull = wetted_mesh(R, L, draft, n_arc)
    body = cpt.FloatingBody(mesh=hull, lid_mesh=hull.generate_lid(z=-LID_DEPTH * draft) if lid else None,
                            dofs=cpt.rigid_body_dofs(only=["Heave"]), center_of_mass=(0.0, 0.0, 0.0))  # fmt: skip
    problems = [cpt.RadiationProblem(body=body, omega=float(w), radiating_dof="Heave", rho=rho) for w in omegas]
    data = cpt.assemble_dataset(cpt.BEMSolver().solve_all(problems, progress_bar=False), hydrostatics=False)
    heave = {"radiating_dof": "Heave", "influenced_dof": "Heave"}
    A = np.asarray(data["added_mass"].sel(**heave).values, dtype=float)
    B = np.asarray(data["radiation_damping"].sel(**heave).values, dtype=float)
    return A, B, int(hull.nb_faces)


def richardson(coarse: float, fine: float, n_coarse: int, n_fine: int) -> float:
    """The first-order (error ~ 1 / n) extrapolation of a value computed with n_coarse and n_fine panels."""
    return (n_fine * fine - n_coarse * coarse) / (n_fine - n_coarse)


def refinement(R: float, L: float, draft: float, rho: float, omega, meshes=REFINE) -> dict:
    """The refinement study: per mesh of `meshes` panels across the arc, the lid-free A_inf and, with the lid, A and
    B at the `STUDY_OMEGA` points of `omega`; and the table mesh's (`N_ARC`) error (`table_error`)."""
    at = [float(omega[round(f * (len(omega) - 1))]) for f in STUDY_OMEGA]
    rows = []
    for n in meshes:
        A, B, panels = _solve(R, L, draft, rho, n, at)
        a_inf = float(_solve(R, L, draft, rho, n, [math.inf], lid=False)[0][0])
        rows.append({"n_arc": n, "panels": panels, "A_inf": a_inf, "A": A.tolist(), "B": B.tolist()})
    return {"omega": at, "rows": rows, "table_error": table_error(rows)}


def table_error(rows: list[dict], n_table: int = N_ARC) -> dict[str, float]:
    """The table mesh's largest relative error in A and in B over the study's frequencies, judged against the finer
    meshes of `rows`: where the study's meshes, coarse to fine, move one way (a trend), the distance to the
    first-order extrapolate (`richardson`) of the table's and the finest; where they do not (the values scatter
    about a limit), the largest distance to a finer mesh's value."""
    by_n = {r["n_arc"]: r for r in rows}
    ns = sorted(by_n)
    finer = [n for n in ns if n > n_table]
    errors = {}
    for key in ("A", "B"):
        worst = 0.0
        for i, t in enumerate(by_n[n_table][key]):
            steps = np.diff([by_n[n][key][i] for n in ns])  # over every mesh of the study, coarse to fine
            if np.all(steps < 0) or np.all(steps > 0):
                limit = richardson(t, by_n[finer[-1]][key][i], n_table, finer[-1])
                worst = max(worst, abs(t / limit - 1.0))
            else:
                worst = max(worst, max(abs(t / by_n[n][key][i] - 1.0) for n in finer))
        errors[key] = worst
    return errors


def compute(R: float, L: float, weight: float, rho: float = 1025.0, omega=OMEGA, order: int = ORDER,
            study: bool = True):  # fmt: skip
    """The solver's heave A(omega), B(omega) (`N_ARC` panels across the wetted arc, with a lid against irregular
    frequencies), the converged A_inf (`A_INF_MESHES`, extrapolated), the fit, and (`study`) the refinement study,
    for the pontoon at the draft that carries `weight`."""
    import capytaine as cpt

    from .hydro import Section, fit_radiation

    cpt.set_logging("ERROR")
    draft = Section(R, L, rho).draft(weight)
    A, B, panels = _solve(R, L, draft, rho, N_ARC, omega)
    (n1, n2) = A_INF_MESHES
    a1, a2 = (float(_solve(R, L, draft, rho, n, [math.inf], lid=False)[0][0]) for n in (n1, n2))
    A_inf = richardson(a1, a2, n1, n2)
    fit = fit_radiation(np.asarray(omega, dtype=float), A, B, A_inf, order=order)
    out = {
        "R": R,
        "L": L,
        "rho": rho,
        "weight": weight,
        "draft": draft,
        "solver": f"capytaine {cpt.__version__}",
        "panels": panels,
        "mesh": {"n_arc": N_ARC, "aspect": ASPECT, "A_inf_from": {str(n1): a1, str(n2): a2}},
        "radiation": fit.as_dict(),
    }
    if study:
        out["refinement"] = refinement(R, L, draft, rho, omega)
    return out


def write_module(tables: dict, target: Path = TARGET) -> Path:
    """`tables` (pontoon name -> `compute`'s result) as the Python module the library imports."""
    text = (
        '"""The heave radiation of each pontoon: the boundary-element solver\'s tables and their fits.\n\n'
        "Written by ``python -m wavecat.hydro_bem`` (``make radiation``); do not edit.\n"
        "`TABLES[name]['radiation']` is a `wavecat.hydro.RadiationModel` as a dict.\n"
        '"""\n\n'
        f"TABLES = {pprint.pformat(tables, width=110, sort_dicts=False)}\n"
    )
    target.write_text(text)
    return target


def pontoons() -> dict[str, tuple[float, float, float, float, np.ndarray]]:
    """Name -> (R [m], L [m], weight [N], rho [kg/m3], frequencies [rad/s]) of every pontoon a table is made for:
    the model's at `OMEGA`, each craft's at `CRAFT_OMEGA`; every one meshed by `wetted_mesh` with `N_ARC`."""
    from .craft import CRAFTS
    from .gasspring import GasSpringParams
    from .hydro import RHO_SEA, G
    from .params import VesselParams

    v, p = VesselParams(), GasSpringParams()
    out = {"model": (p.R, p.L, (v.ms + v.mu) * G, RHO_SEA, OMEGA)}
    for name, craft in CRAFTS.items():
        out[name] = (craft.radius, craft.half_length, craft.weight, craft.rho, CRAFT_OMEGA)
    return out


def refinement_markdown(name: str, result: dict) -> str:
    """The refinement study of one pontoon as a Markdown table (what ``make radiation`` prints)."""
    study = result["refinement"]
    w = study["omega"]
    lines = [f"{name}: refinement (panels across the wetted arc; A_inf without the lid; A, B with it)", "",
             "| n | panels | A_inf [kg] | " + " | ".join(f"A({x:.3g}) [kg] | B({x:.3g}) [N s/m]" for x in w) + " |",
             "|---" * (3 + 2 * len(w)) + "|"]  # fmt: skip
    for r in study["rows"]:
        cells = [f"{a:.1f} | {b:.1f}" for a, b in zip(r["A"], r["B"], strict=True)]
        lines.append(f"| {r['n_arc']} | {r['panels']} | {r['A_inf']:.1f} | " + " | ".join(cells) + " |")
    e = study["table_error"]
    lines += [
        "",
        f"A_inf {result['radiation']['A_inf']:.1f} kg (extrapolated from n = "
        f"{', '.join(result['mesh']['A_inf_from'])}); the table's mesh (n = {result['mesh']['n_arc']}) "
        f"within {100 * e['A']:.2f} % (A) and {100 * e['B']:.2f} % (B) of the converged values (`table_error`)",
    ]
    # fmt: skip
    return "\n".join(lines)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m wavecat.hydro_bem", description=__doc__)
    parser.add_argument("--out", type=Path, default=TARGET, help="the module to write")
    parser.add_argument("--only", nargs="*", default=None, help="compute only these pontoons (testing)")
    parser.add_argument("--no-study", action="store_true", help="the tables without the refinement study (testing)")
    args = parser.parse_args(argv)
    tables = {}
    for name, (R, L, weight, rho, omega) in pontoons().items():
        if args.only is not None and name not in args.only:
            continue
        started = time.perf_counter()
        tables[name] = result = compute(R, L, weight, rho, omega=omega, study=not args.no_study)
        seconds = time.perf_counter() - started  # its time is said, not written
        r = result["radiation"]
        print(f"{name}: draft {result['draft']:.4f} m, A_inf {r['A_inf']:.2f} kg, fit order {len(r['b'])}, errors "
              f"{100 * r['added_mass_error']:.1f} % (A), {100 * r['damping_error']:.1f} % (B) ({result['panels']} "
              f"panels, {seconds:.1f} s)", flush=True)  # fmt: skip
        if "refinement" in result:
            print(refinement_markdown(name, result), flush=True)
    write_module(tables, args.out)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
