# Time per pipeline stage per frame of one replay (the analogue of JFR 2009 figures 7 and 15),
# from a flatland-server --trace CSV:
#   gnuplot -e "trace='NAME.trace.csv'; out='stages-NAME.svg'; name='NAME'" stages.gp
set terminal svg size 900,420 dynamic font "sans,11" background rgb "white"
set output out
set datafile separator ","
set key outside right top vertical
set xlabel "frame"
set ylabel "ms"
set grid ytics
set title name . ": time per stage per frame (stacked) and latency"
set style fill solid 0.85 noborder
# Columns: 3 source, 4 depth, 5 odometry, 6 mapper, 7 publish, 8 persistence, 9 latency.
plot trace using 1:($3+$4+$5+$6+$7+$8) skip 1 with filledcurves x1 lc rgb "#9467bd" title "persistence", \
     trace using 1:($3+$4+$5+$6+$7) skip 1 with filledcurves x1 lc rgb "#8c564b" title "publish", \
     trace using 1:($3+$4+$5+$6) skip 1 with filledcurves x1 lc rgb "#d62728" title "mapper (keyframes)", \
     trace using 1:($3+$4+$5) skip 1 with filledcurves x1 lc rgb "#2ca02c" title "odometry", \
     trace using 1:($3+$4) skip 1 with filledcurves x1 lc rgb "#ff7f0e" title "depth", \
     trace using 1:3 skip 1 with filledcurves x1 lc rgb "#1f77b4" title "source", \
     trace using 1:($9 >= 0 ? $9 : 1/0) skip 1 with lines lw 1 lc rgb "black" title "latency"
