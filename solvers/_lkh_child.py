"""Child process for ``solvers.lkh``: reads {"params", "problem"} JSON on stdin, prints
``TOUR [...]`` (0-based). A C abort here kills only this process."""

import json
import sys

from solvers.lkh import run_lkh


def main() -> int:
    job = json.loads(sys.stdin.read())
    tour = run_lkh(job["params"], job["problem"])
    sys.stdout.write("TOUR " + json.dumps(tour) + "\n")
    sys.stdout.flush()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
