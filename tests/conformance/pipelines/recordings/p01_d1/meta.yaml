ilbert_recording: 1
task: reach
participant: p01
demo: 1
fps: 30
frames: 20
entities: [cube, hand.wrist]
