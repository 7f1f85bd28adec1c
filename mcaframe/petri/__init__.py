"""Package marker; see the files beside it."""
