run: execute {pipelines}/trash_disposal.yaml --no-teacher --model model
exit: 2
needs: [model]
file: bt.xml
message: 'port hi="{limit}" reads blackboard entry ''limit'', which is only set while the tree runs'
