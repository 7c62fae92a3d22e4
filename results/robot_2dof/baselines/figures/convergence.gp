# Tuning convergence — robot_2dof (global: NLopt running best; local: Ceres)
# Written by smctune report; re-render with `gnuplot convergence.gp`.
if (!exists("format")) format = 'png'
if (!exists("outfile")) outfile = 'convergence' . '.' . format
if (format eq 'svg') {
  set terminal svg noenhanced size 900,420 font 'sans,11' background '#ffffff'
} else {
  set terminal pngcairo noenhanced size 900,420 font 'sans,11'
}
set output outfile
set datafile separator ','
set grid
set key outside right top vertical spacing 1.1 font ',11'
set multiplot layout 1,1 title 'Tuning convergence — robot_2dof (global: NLopt running best; local: Ceres)' font ',13' margins 0.10,0.76,0.138095,0.880952 spacing 0.08,0.130952
set xlabel 'objective evaluations'
set ylabel 'robust cost (0.5 = published INTSMC; log scale)'
set logscale y
set xrange [*:*]
plot 'convergence.csv' using 1:2 with lines lc rgb '#1f77b4' dt 2 lw 1.3 title 'published_intsmc', \
     'convergence.csv' using 3:4 with lines lc rgb '#d62728' dt 2 lw 1.3 title 'published_ntsmc', \
     'convergence.csv' using 5:6 with steps lc rgb '#1f77b4' dt 1 lw 1.6 title 'tuned_intsmc global', \
     'convergence.csv' using 7:8 with linespoints lc rgb '#1f77b4' dt 1 lw 1.6 pt 7 ps 0.6 title 'tuned_intsmc local', \
     'convergence.csv' using 9:10 with steps lc rgb '#d62728' dt 1 lw 1.6 title 'tuned_ntsmc global', \
     'convergence.csv' using 11:12 with linespoints lc rgb '#d62728' dt 1 lw 1.6 pt 7 ps 0.6 title 'tuned_ntsmc local', \
     'convergence.csv' using 13:14 with steps lc rgb '#2ca02c' dt 1 lw 1.6 title 'tuned_smc_bl global', \
     'convergence.csv' using 15:16 with linespoints lc rgb '#2ca02c' dt 1 lw 1.6 pt 7 ps 0.6 title 'tuned_smc_bl local', \
     'convergence.csv' using 17:18 with steps lc rgb '#9467bd' dt 1 lw 1.6 title 'tuned_sta global', \
     'convergence.csv' using 19:20 with linespoints lc rgb '#9467bd' dt 1 lw 1.6 pt 7 ps 0.6 title 'tuned_sta local', \
     'convergence.csv' using 21:22 with steps lc rgb '#ff7f0e' dt 1 lw 1.6 title 'tuned_pid global', \
     'convergence.csv' using 23:24 with linespoints lc rgb '#ff7f0e' dt 1 lw 1.6 pt 7 ps 0.6 title 'tuned_pid local', \
     'convergence.csv' using 25:26 with steps lc rgb '#8c564b' dt 1 lw 1.6 title 'tuned_pid_ff global', \
     'convergence.csv' using 27:28 with linespoints lc rgb '#8c564b' dt 1 lw 1.6 pt 7 ps 0.6 title 'tuned_pid_ff local'
unset multiplot
