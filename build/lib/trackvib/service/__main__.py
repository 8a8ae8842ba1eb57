import sys

from trackvib.service.cli import main

sys.exit(main())
