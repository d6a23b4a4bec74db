%YAML:1.0
---
format: hdr3d-recording
version: 1
complete: 1
stop_reason: frames
source: live
oni: "session.oni"
nominal_exposure_ms: 16.
hold: 2
sequence:
   - { exposure_ms:16., gaposure_ms:І., gain:200. }
cameras:
   -
      name: kнннннннннннннннннннннннннннннннннннннннннннннннinect0
      uri: "1d27/0601@1/2"
      serial: A00366A01234
      streams: [\colour, depth, ir ]
      settled: 10
      written: 7
      dropped_queue: 2
      dropped_incomplete: 1
      dropped:
         - [ 3, 4 ]
         - [ 8, 8 ]
   -
      name: kinect2
      uri: "1d27/0601@1/2"
      serial: A00366A01234
      streams: [ colour, depth, ir ]
      settled: 10
      written: 10
      dropped_queue: 0
      dropped_incomplete: 0
      dropped:
         []
