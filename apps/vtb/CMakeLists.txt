# the vtb command (filled below)
