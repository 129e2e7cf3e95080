#!/usr/bin/env python3
"""Start the floatgs web UI on the default scene: python run_server.py [--port P] [--scene S] [--token T].

It prints the pilot link (it carries the access token: open it in the browser) and a watch-only link.
The options are those of `floatgs serve` (`python run_server.py --help`).
"""

import sys

from floatgs.cli import main

if __name__ == "__main__":
    sys.exit(main(["serve", *sys.argv[1:]]))
