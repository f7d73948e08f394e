"""Reading a log back: verifying it, summarising it (`tether inspect`) and plotting the paper's figures."""
