#!/usr/bin/env python3
"""The benchmark as a script: ``python scripts/bench.py [same options as `neurotrack bench`]``."""

import sys

from neurotrack.cli import main

if __name__ == "__main__":
    sys.argv = ["neurotrack", "bench", *sys.argv[1:]]
    main()
