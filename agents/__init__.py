"""Robot controllers: the paper's local steering strategy (§III-§V) as pure functions of a reading."""
