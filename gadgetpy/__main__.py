import sys

from gadgetpy.cli import main

sys.exit(main())
