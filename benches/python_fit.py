"""The Python package's overhead over the in-process Rust call, and its import time.

    python benches/python_fit.py        # from the project root, walkcycle installed

Times `walkcycle.fit` of thesis trial 2 (the request `cargo bench --bench fit`'s
`fit_trial2_request_document` makes in Rust: read the CSV, fit, the document as
text) and prints the median and the minimum over many calls, then the import time of
`walkcycle` in a fresh interpreter. Compare the fit with the Rust benchmark's median
taken on the same machine at the same time."""

import os
import statistics
import subprocess
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
TRIAL02 = os.path.join(ROOT, "data", "thesis", "trial02.csv")


def main():
    import walkcycle

    for _ in range(5):
        walkcycle.fit(TRIAL02)
    times = []
    for _ in range(100):
        t0 = time.perf_counter()
        walkcycle.fit(TRIAL02)
        times.append(time.perf_counter() - t0)
    print(f"walkcycle.fit(trial02): median {statistics.median(times) * 1e3:.3f} ms, "
          f"min {min(times) * 1e3:.3f} ms over {len(times)} calls")
    # What the boundary adds to the Rust work, piece by piece (each far shorter than a
    # fit, so its minimum is robust to a busy machine): the options JSON and the
    # wrapper, the worker thread with the GIL released (a request that fails at once,
    # off the GIL), and parsing the document.
    import json
    from walkcycle import _walkcycle as native
    text = native.request_json("fit", TRIAL02)

    def best(f, n=2000):
        out = []
        for _ in range(n):
            t0 = time.perf_counter()
            f()
            out.append(time.perf_counter() - t0)
        return min(out)

    def detached_noop():
        try:
            native.inverse_dynamics_json("no-such-file.csv")
        except walkcycle.BadDataError:
            pass

    parts = {
        "options JSON": best(lambda: walkcycle._fit_options(None, None, "lm", (), False, False,
                                                            False, 0.0, 60.0, ())),
        "thread, GIL released": best(detached_noop),
        "document parsed": best(lambda: json.loads(text)),
    }
    total = sum(parts.values())
    print("boundary overhead: " + ", ".join(f"{k} {v * 1e6:.0f} us" for k, v in parts.items())
          + f"; total {total * 1e6:.0f} us = {100 * total / min(times):.1f} % of the fastest call")
    imports = []
    for _ in range(7):
        out = subprocess.run(
            [sys.executable, "-c",
             "import time; t0 = time.perf_counter(); import walkcycle; "
             "print(time.perf_counter() - t0)"],
            capture_output=True, text=True, check=True)
        imports.append(float(out.stdout))
    print(f"import walkcycle: median {statistics.median(imports) * 1e3:.1f} ms, "
          f"min {min(imports) * 1e3:.1f} ms (NumPy is imported at first use)")
    wheels = [f for f in os.listdir(os.path.join(ROOT, "target", "wheels"))
              if f.startswith("walkcycle-")] if os.path.isdir(
        os.path.join(ROOT, "target", "wheels")) else []
    for w in wheels:
        size = os.path.getsize(os.path.join(ROOT, "target", "wheels", w))
        print(f"wheel {w}: {size / 1e6:.2f} MB")


if __name__ == "__main__":
    main()
