"""`python -m mcaframe` is the same as the `mcaframe` command."""

import sys

from mcaframe.cli import main

sys.exit(main())
