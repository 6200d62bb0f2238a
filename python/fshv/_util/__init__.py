"""Private helpers shared by every layer: argument checks, the progress bar, plotting
helpers and the Ctrl-C latch. Nothing here imports another part of fshv."""
