import sys

from sb3_hgat.tune.cli import main

sys.exit(main())
