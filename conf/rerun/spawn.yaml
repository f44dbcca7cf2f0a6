# Stream to a live viewer (needs a display) and also save the file.
mode: spawn
