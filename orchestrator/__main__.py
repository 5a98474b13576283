"""``python -m wavecat.orchestrator`` runs the ``wavecat`` command line."""

from .cli import main

raise SystemExit(main())
