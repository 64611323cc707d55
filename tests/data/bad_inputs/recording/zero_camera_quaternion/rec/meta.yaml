ilbert_recording: 1
task: trash_disposal
participant: p01
demo: 1
fps: 30
frames: 20
entities: [trash]
camera: {width: 1280, height: 720, fx: 605, fy: 605, cx: 639.5, cy: 359.5,
         position: [0.40, -0.12, 0.85], orientation: [0, 0, 0, 0]}
