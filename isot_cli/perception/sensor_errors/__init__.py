"""The sensors' error models of ``perception.realism: lab`` (:mod:`isot_cli.config.sensing`; docs/sensing.md):
one module per sensor, each applied where the ideal reading is made."""
