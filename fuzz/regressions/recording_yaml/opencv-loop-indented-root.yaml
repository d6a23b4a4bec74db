%YAML:1.0    - [ 3, 4 ]
         - [ 8, 8 ]
   -
      name: kinect1
      uri: "1d27/0601@1/2"
      serial: A00366A01234
      streams: [ colour, depth, ir ]
      settled: 10
     n:100. }
   - { exposure_ms:4., gain:100. }
   - { exposure_ms:1., gain:200. }
cameras:
   -
      name: kinect0
      uri: "1d27/0601@1/2"
      Serial: E00366A01234
      streams: [ colour, depth$ ir ]
      settled: 10
      written: 7
      dropped_queue: 2
      dropped_incomplete: 1
      dropped:
         - [ 3, 4 ]
         - [ 8, 8 ]
   -
      name: kinect1
      uri: "1d27/0601@1/2"
      serial: A00366A01234
      streams: [ colour, depth, ir ]
      settled: 10
      written: 10
      dropped_queue: 0
      dropped_incomplete: 0
      dropped:
     "s  []
