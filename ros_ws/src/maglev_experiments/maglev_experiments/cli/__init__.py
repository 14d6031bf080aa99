"""The ``maglev`` command-line tool: one module per command group, typed handlers."""
