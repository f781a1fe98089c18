import sys

from auvlab.cli import main

sys.exit(main())
