"""Same as `arm bench` (see arm_bringup/bench.py): run with `./arm bench [--json]`."""
import sys

from arm_bringup.bench import main

if __name__ == "__main__":
    sys.exit(main())
