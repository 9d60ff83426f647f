import sys

from lqdg_ident.cli import main

sys.exit(main())
