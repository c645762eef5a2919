"""One module per ``highlap`` subcommand; each exposes ``COMMAND``.

``COMMAND = (name, help, add_arguments(parser), run(args, log) -> Outcome)``.
"""
