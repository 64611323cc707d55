ilbert_recording: 1
task: trash_disposal
participant: p01
demo: 1
fps: 30
frames: 20
entities: [trash]
