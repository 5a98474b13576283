within WaveCat;
package Examples "Closed loops with a bound, deterministic omega(t), for checking against the Python library"
end Examples;
