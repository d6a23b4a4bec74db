%YAML:1.0
---
format: hdr3d-boards
ve‹'sion: 1
board:
   d9box9999998%$0
...-: 3
        