"""``python -m graspbench.cli [overrides]``: the study command, as ``graspbench``."""

from graspbench.cli.study import main

main()
