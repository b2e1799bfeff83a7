import sys

from arena_planners.arena.cli import main

sys.exit(main())
