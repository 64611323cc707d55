run: execute {pipelines}/trash_disposal.yaml --no-teacher --model model
exit: 2
needs: [model]
file: bt.xml
message: '<Parallel> is a BehaviorTree.CPP node that ilbert''s runtime does not execute (supported: Sequence'
