"""`python -m dahm.bench`: the benchmark runner."""

import sys

from . import main

sys.exit(main())
