#!/usr/bin/env python3
"""Start the floatgs web UI on the default scene: python run_server.py [--host H] [--port P] [--scene S]."""

import sys

from floatgs.cli import main

if __name__ == "__main__":
    sys.exit(main(["serve", *sys.argv[1:]]))
