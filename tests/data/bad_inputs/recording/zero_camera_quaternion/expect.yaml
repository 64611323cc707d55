run: extract {pipelines}/trash_disposal.yaml --recording rec --out {tmp}/out
exit: 2
file: meta.yaml:9:54
message: orientation needs qx qy qz qw, finite and not all zero
