"""Build dist/GustSection.fmu: the same as `gustfmu build-fmu [-o OUT]`."""

import sys

from gustfmu.cli import main

if __name__ == "__main__":
    sys.exit(main(["build-fmu", *sys.argv[1:]]))
