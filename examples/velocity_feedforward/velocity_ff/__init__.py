"""A stewart-pin plugin: the ``velocity-ff`` controller and the ``valve_wear`` fault.

Installed (``pip install examples/velocity_feedforward``), its entry points make both known to
``stewart-pin simulate --spec``, to campaigns and to ``--help``; nothing in stewart-pin changes.
"""
