import sys

from hoctl.cli import main

sys.exit(main())
