"""``python -m cosim.ffrf_sole [--out DIR]``: the mode-convergence study."""

import sys

from cosim.ffrf_sole.convergence import main

sys.exit(main())
