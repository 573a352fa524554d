# plugins/mechanics: see the issue that builds it.
