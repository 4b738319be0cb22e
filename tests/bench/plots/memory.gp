# Memory per frame of one replay (the analogue of JFR 2009 figures 8 and 16): the server's
# resident memory and the map's own bytes, from a flatland-server --trace CSV:
#   gnuplot -e "trace='NAME.trace.csv'; out='memory-NAME.svg'; name='NAME'" memory.gp
set terminal svg size 900,420 dynamic font "sans,11" background rgb "white"
set output out
set datafile separator ","
set key outside right top vertical
set xlabel "frame"
set ylabel "MB"
set yrange [0:*]
set grid ytics
set title name . ": memory per frame"
# Columns: 11 rss_bytes, 12 map_bytes.
plot trace using 1:($11/1e6) skip 1 with lines lw 2 lc rgb "#1f77b4" title "resident (RSS)", \
     trace using 1:($12/1e6) skip 1 with lines lw 2 lc rgb "#d62728" title "map"
