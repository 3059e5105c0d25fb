"""``python -m hexa_gym COMMAND ...``: the ``hexa-gym`` command (:mod:`hexa_gym.cli`)."""

import sys

from hexa_gym.cli import main

if __name__ == "__main__":
    sys.exit(main())
