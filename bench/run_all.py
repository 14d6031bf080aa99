"""``make bench``: run every benchmark in bench/ and print one table of figures and ratios."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
#: Run only when named (``python bench/run_all.py bench_soak``): they take minutes.
LONG = {"bench_soak"}


def main() -> int:
    selected = sys.argv[1:]
    for path in sorted(HERE.glob("bench_*.py")):
        if (selected and path.stem not in selected) or (not selected and path.stem in LONG):
            continue
        spec = importlib.util.spec_from_file_location(path.stem, path)
        module = importlib.util.module_from_spec(spec)
        assert spec.loader is not None
        spec.loader.exec_module(module)
        print(f"== {path.stem}", flush=True)
        module.main()
    return 0


if __name__ == "__main__":
    sys.exit(main())
