run: execute {pipelines}/trash_disposal.yaml --no-teacher --model model
exit: 2
needs: [model]
file: history.jsonl:1
message: "range bound 'nan' is not a number"
