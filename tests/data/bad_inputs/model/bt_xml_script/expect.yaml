run: execute {pipelines}/trash_disposal.yaml --no-teacher --model model
exit: 2
needs: [model]
file: bt.xml
message: '<grasp_trash>: _skipIf is a BehaviorTree.CPP script'
