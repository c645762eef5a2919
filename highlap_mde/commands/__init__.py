"""One module per ``highlap`` subcommand; each exposes ``COMMAND``.

``COMMAND = (name, help, add_arguments(parser), run(args, log) -> Outcome)``.

A command imports its stages inside ``run``: the command line is built from every
command module, and ``highlap --help`` should not load the planner and the geometry
kernels (1.5 s) to print it. Nothing here imports ``highlap_mde.cli``.
"""
