import sys

from fem_granular.cli.main import main

sys.exit(main())
