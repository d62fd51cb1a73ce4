# Fills a kernel's regions `// >>> your lines` ... `// <<< your lines` as a student would:
#   awk -v files="FIRST.txt [SECOND.txt ...]" -f fill_lines.awk KERNEL.cpp > FILLED.cpp
# The k-th region's lines are replaced by the k-th file's (the markers stay); a region without a
# file is kept as it is. Used by exercises.sh (reference_lines.txt) and wrong_kernels.sh (starters).
BEGIN { count = split(files, list, " ") }
/\/\/ >>> your lines/ {
    print
    if (++region <= count) {
        while ((getline line < list[region]) > 0) print line
        close(list[region])
        skip = 1
    }
    next
}
/\/\/ <<< your lines/ { skip = 0 }
!skip { print }
