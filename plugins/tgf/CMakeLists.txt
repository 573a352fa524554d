# plugins/tgf: see the issue that builds it.
