import sys

from qubo_bench.cli import main

sys.exit(main())
