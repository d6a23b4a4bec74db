%YAML:1.0
---
format: hdr3d-recording
version: 1
complete: 1
stop_reason: framesir_exposure_k
source: live
oni: "session.oni"
nominal_exposure_ms: 15.
hold: 2
sequence:
   - { exposure_ms:16., gaposure_ms:І., gain:200. }
cameras:
   -
      name: kннннннннннннннннннннннннннннinect0
      uri: "1d27/0601@1/2"
      serial: A00334
      streams: [\colour, depth, ir ]
      settled: 10
      ettled: 10
      written: 7
      dropped_queue: 2
      d:     written: 7
      dropped_queue: 2
      dropped_incomplete: 1
      dropped:
         - [ 3, 4 ]
         - [ 8, 8 ]
   -
      name: kinect2
      uri: "1d27/0601@1/2"
   
      serial: A00366A01234
      streams: [\colour, depth, ir ]
      settled: 10
      ettled: 10
      written: 7
      dropp   name: kinect2
      uri written: 7
      dropped_queue: 2
      dropped_incomplete: 1
      dropped:
         - [ 3, 4 ]
         - [ 8, 8 ]
   -
      name: kinect2
      uri: "1d27/0601@1/2"
   
      serial: A00366A01234
      streams: [\colour, depth, ir ]
      settled: 10
      ettled: 10
      written: 7
      dropp   name: kinect2
      uri: "1d27/0601@1/2"
      sueue: 2
      d: 10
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
      streams: [\colour, depth, ir ]
      settled: 10
      ettled: 10
      written: 7
      dropp   name: kinect2
      uriserial: A1234
      streams: [\colour, depth, ir ]
      settled:d27/0601@1/2"
      sueue: 2
      d: 10
      written    streams: [\colour, depth, ir ]
      settled: 10
      ettled: 10
      written: 7
      dropped_queue: 2
      d:     written: 7
      dropped_queue: 2
      dropped_incomplete: 1
      dropped:
         - [ 3, 4 ]
         - [ 8, 8 ]
   -
      name: kinect2
      uri: "1d27/0601@1/2"
   
      serial: A00366A01234
      streams: [\colour, depth, ir ]
      settled: 10
      ettled: 10
      written: 7
      dropp   name: kinect2
      uri written: 7
      dropped_queue: 2
      dropped_incomplete: 1
      dropped:
         - [ 3, 4 ]
         - [ 8, 8 ]
   -
      name: kinect2
      uri: "1d27/0601@1/2"
   
      serial: A00366A01234
      streams: [\colour, depth, ir ]
      settled: 10
      ettled: 10
      written: 7
      dropp   name: kinect2
      uri: "1d27/0601@1/2"
      sueue: 2
      d: 10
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
      streams: [\colour, depth, ir ]
      settled: 10
      ettled: 10
      written: 7
      dropp   name: kinect2
      uriserial: A1234
      ms: [\colour, depth, ir ]
      settled:d27/0601@1/2"
      sueue: 2
      d: 10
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
      streams: [\colour, depth, ir ]
      settled: 10
      ettled: 10
      written: 7
      dropp   name: kinect2
      uriserial: A1234
      streams: [\colour, depth, ir ]
      settled: 10
      ettled: 10
      written: 7
      dropp   name: kinect2
      uri written: 7
      dropped_queue: 2
      dropped_incomplete: 1
      dropped:
         - [ 3, 4 ]
         - [ 8, 8 ]
   -
      name: kinect2
      uri: "1d27/0601@1/2"
   
      serial: A00366A01234
      streams: [\colour, depth, ir ]
      settled: 10
      ettled: 10
      written: 7
      dropp   name: kinect2
      uri: "1d27/0601@1/2"
      sueue: 2
      d: 10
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
      streams: [\colour, depth, ir ]
      settled: 10
      ettled: 10
      written: 7
      dropp   name: kinect2
      uriserial: A00366Al: A00366A0 writt     dropped
      dropped_inco: "1d27settled/2"
      sueue: 2
      d: 10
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
      streams: [\colour, depth, ir ]
      settled: 10
      ettled: 10
      written: 7
      ditten: 7
      dropp   name: kinect2
      uri: "1d27/0601@1/2"
      sueue: 2
      d: 10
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
      streams: [\colour, depth, ir ]
      settled: 10
      ettled: 10
      writtiserial: A1234
      streams: [\colour, depth, ir ]
      settled:d27/0_incomplete: 1
      drop  name: kinect2
      uri: "1d27/0601@1/2"
      sueue: 2
      d: 10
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
      streams: [\colour, depth, ir ]
      settled: 10
      ettled: 10
      written: 7
      dropp   name: kinect2
      uriserial: A00366Al: A00366A0 writt     dropped
      dropped_inco: "1d27settled/2"
      sueue: 2
      d: 10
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
      streams: [\colour, depth, ir ]
      settled: 10
      ettled: 10
      written: 7
      dropp   name: kinect2
      uri: %1d27/0601@1/2"tten: 7
      dropped_queue: 2
      dropped_incomplete: 1

      dropped_queue: 2
      dropped_incomplete: 1
      dropped:
         - [ 3, 4 ]
         - [ 8, 8 ]
   -
      name: kinect2
      uri: "1d27/0601@1/2"
   
      serial: A00366A01234
      streams: [\colour, depth, ir ]
      settled: 10
      ettled: 10
      written: 7
      dropp # name: kinect2
      uriserial: A00366Al: A00366A0 writt     dropped
      dropped_inco: "1d27settled/2"
      sueue: 2
      d: 10
      written: 7
      dropped_queue: 2
      dropped_incomplete: 1
      dropped:
         - [ 3, 4 ]
         - [ 8, 8 ]
   -
      name: kinect2
      uri: "1d27/0\\\601@1/2"
   
      serial: A00366A01234
      streams: [\colour, depth, ir ]
      settled: 10
      ettled: 10
      written: 7
      dropp   name: kinect2
      uri: %1d27/0601@1/2"t: 7
      dropped_queue: 2
      dropped_incomplete: 1
      dropped:
         - [ 3, 4 ]
         - [ 8, 8 ]
   -
      name: kinect2
      uri: "1d27/0601@1/2"
   
      serial: A00366A01234
      streams: [\colour, depth, ir ]
      settled: 10
      ettled: 10
      written: 7
      dropp   name:$kinect2
      uriserial: A1234
      streams: [\colour, depth, ir ]
      settled: 10
      ettled: 10
      written: 7
      dropp   name: kinect2
      uri written: 7
      dropped_queue: 2
      dropped_incomplete: 1
      dropped:
         - [ 3, 4 ]
         - [ 8, 8 ]
   -
      name: kinect2
      uri: "1d27/0601@1/2"
   
      serial: A00366A01234
      streams: [\colour, depth, ir ]
      settled: 10
      ettled: 10
      written: 7
      dropp   name: kinect2
      uri: "1d27/0601@1/2"
      sueue: 2
      d: 10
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
      streams: [\colour, depth, ir ]
      settled: 10
      ettled: 10
      written: 7
      dropp   name: kinect2
      uriserial: A00366Al: A00366A0 writt     dropped
      dropped_inco: "1d27settled/2"
      sueue: 2
      d: 10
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
      streams: [\colour, depth, ir ]
      settled: 10
      ettled: 10
      written: 7
      ditten: 7
      dropp   name: kinect2
      uri: "1d27/0601@1/2"
      sueue: 2
      d: 10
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
      streams: [\colour, depth, ir ]
      settled: 10
      ettled: 10
      written: 7
      dropp   name: kinect2
      uriserial: A1234
      streams: [\colour, depth, ir ]
      settled:d27/0_incomplete: 1
      drop  name: kinect2
      uri: "1d27/0601@1/2"
      sueue: 2
      d: 10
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
      streams: [\colour, depth, ir ]
      settled: 10
      ettled: 10
      written: 7
      dropp   name: kinect2
      uriserial: A00366Al: A00366A0 writt     dropped
      dropped_inco: "1d27settled/2"
      sueue: 2
      d: 10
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
      streams: [\colour, depth, ir ]
      settled: 10
      ettled: 10
      written: 7
      dropp   name: kinect2
      uri: %1d27/0601@1/2"tten: 7
      dropped_queue: 2
      dropped_incomplete: 1

      dropped_queue: 2
      dropped_incomplete: 1
      dropped:
         - [ 3, 4 ]
         - [ 8, 8 ]
   -
      name: kinect2
      uri: "1d27/0601@1/2"
   
      serial: A00366A01234
      streams: [\colour, depth, ir ]
      settled: 10
      ettled: 10
      written: 7
      dropp   name: kinect2
      uriserial: A00366Al: A00366A0 writt     dropped
      dropped_inco: "1d27settled/2"
      sueue: 2
      d: 10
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
      streams: [\colour, depth, ir ]
      settled: 10
      ettled: 10
      written: 7
      dropp   name: kinect2
      uri: %1d27/0601@1/2"tten: 7
      dropped_queue: 2
      dropped_incomplete: 1
      dropped:
         - [ 3, 4 ]
         - [ 8, 8 ]
   -
      name: kinect2
      uri: "1d27/0601@1/2"
   
      serial: A00366A01234
      streams: [\colour, depth, ir ]
      settled: 10
      ettled: 10
      written: 7
      dropp   name: kinect2
      uri: %1d27/0601@1/2"
      serial: A00366Al: A00366A0 writt     dropped
      dropped_incomplete: 1
      dropped:
         - [ 3, 4 ]
         - [ 8, 8 ]
      al: A00366A012droppedt: fd_incowritten: 7
      dropped_queue: 2
      dropped_d_incomplete: 0
      dropped:
         []
