import sys

from sb3_hgat.cli import main

sys.exit(main())
