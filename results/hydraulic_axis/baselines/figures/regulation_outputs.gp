# Tracked outputs vs reference — hydraulic_axis, regulation (nominal member)
# Written by smctune report; re-render with `gnuplot regulation_outputs.gp`.
if (!exists("format")) format = 'png'
if (!exists("outfile")) outfile = 'regulation_outputs' . '.' . format
if (format eq 'svg') {
  set terminal svg noenhanced size 900,420 font 'sans,11' background '#ffffff'
} else {
  set terminal pngcairo noenhanced size 900,420 font 'sans,11'
}
set output outfile
set datafile separator ','
set grid
set key outside right top vertical spacing 1.1 font ',11'
set multiplot layout 1,1 title 'Tracked outputs vs reference — hydraulic_axis, regulation (nominal member)' font ',13' margins 0.10,0.76,0.138095,0.880952 spacing 0.08,0.130952
set xlabel 'time (s)'
set ylabel 'x_p (m)'
unset logscale y
set xrange [*:*]
plot 'regulation_outputs.csv' using 1:2 with lines lc rgb '#000000' dt 3 lw 2 title 'reference', \
     'regulation_outputs.csv' using 1:3 with lines lc rgb '#1f77b4' dt 2 lw 1.3 title 'published_intsmc', \
     'regulation_outputs.csv' using 1:4 with lines lc rgb '#d62728' dt 2 lw 1.3 title 'published_ntsmc', \
     'regulation_outputs.csv' using 1:5 with lines lc rgb '#1f77b4' dt 1 lw 1.6 title 'tuned_intsmc', \
     'regulation_outputs.csv' using 1:6 with lines lc rgb '#d62728' dt 1 lw 1.6 title 'tuned_ntsmc', \
     'regulation_outputs.csv' using 1:7 with lines lc rgb '#2ca02c' dt 1 lw 1.6 title 'tuned_smc_bl', \
     'regulation_outputs.csv' using 1:8 with lines lc rgb '#9467bd' dt 1 lw 1.6 title 'tuned_sta', \
     'regulation_outputs.csv' using 1:9 with lines lc rgb '#ff7f0e' dt 1 lw 1.6 title 'tuned_pid', \
     'regulation_outputs.csv' using 1:10 with lines lc rgb '#8c564b' dt 1 lw 1.6 title 'tuned_pid_ff'
unset multiplot
