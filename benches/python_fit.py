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
    imports = []
    for _ in range(7):
        out = subprocess.run(
            [sys.executable, "-c",
             "import time; t0 = time.perf_counter(); import walkcycle; "
             "print(time.perf_counter() - t0)"],
            capture_output=True, text=True, check=True)
        imports.append(float(out.stdout))
    print(f"import walkcycle: median {statistics.median(imports) * 1e3:.1f} ms, "
          f"min {min(imports) * 1e3:.1f} ms (numpy included)")
    wheels = [f for f in os.listdir(os.path.join(ROOT, "target", "wheels"))
              if f.startswith("walkcycle-")] if os.path.isdir(
        os.path.join(ROOT, "target", "wheels")) else []
    for w in wheels:
        size = os.path.getsize(os.path.join(ROOT, "target", "wheels", w))
        print(f"wheel {w}: {size / 1e6:.2f} MB")


if __name__ == "__main__":
    main()
