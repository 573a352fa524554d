# plugins/healing: see the issue that builds it.
