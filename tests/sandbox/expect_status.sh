#!/bin/bash
# expect_status.sh STATUS COMMAND...: passes when COMMAND exits with STATUS.
want=$1
shift
"$@"
got=$?
[ "$got" -eq "$want" ] || { echo "exit status $got, expected $want"; exit 1; }
