# Accuracy against effort — hydraulic_axis (rms of u relative to published_intsmc)
# Written by smctune report; re-render with `gnuplot pareto.gp`.
if (!exists("format")) format = 'png'
if (!exists("outfile")) outfile = 'pareto' . '.' . format
if (format eq 'svg') {
  set terminal svg noenhanced size 900,420 font 'sans,11' background '#ffffff'
} else {
  set terminal pngcairo noenhanced size 900,420 font 'sans,11'
}
set output outfile
set datafile separator ','
set grid
set key outside right top vertical spacing 1.1 font ',11'
set multiplot layout 1,1 title 'Accuracy against effort — hydraulic_axis (rms of u relative to published_intsmc)' font ',13' margins 0.10,0.76,0.138095,0.880952 spacing 0.08,0.130952
set xlabel 'rms of u, worst member and input / reference'
set ylabel 'worst-case score J (1 = published INTSMC)'
unset logscale y
set xrange [*:*]
plot 'pareto.csv' using 1:2 with points lc rgb '#1f77b4' dt 2 lw 1.3 pt 4 ps 1.8 title 'published_intsmc', \
     'pareto.csv' using 3:4 with points lc rgb '#d62728' dt 2 lw 1.3 pt 4 ps 1.8 title 'published_ntsmc', \
     'pareto.csv' using 5:6 with points lc rgb '#1f77b4' dt 1 lw 1.6 pt 5 ps 1.8 title 'tuned_intsmc', \
     'pareto.csv' using 7:8 with linespoints lc rgb '#1f77b4' dt 1 lw 1.6 pt 7 ps 0.6 title 'intsmc front', \
     'pareto.csv' using 9:10 with points lc rgb '#d62728' dt 1 lw 1.6 pt 5 ps 1.8 title 'tuned_ntsmc', \
     'pareto.csv' using 11:12 with linespoints lc rgb '#d62728' dt 1 lw 1.6 pt 7 ps 0.6 title 'ntsmc front', \
     'pareto.csv' using 13:14 with points lc rgb '#2ca02c' dt 1 lw 1.6 pt 5 ps 1.8 title 'tuned_smc_bl', \
     'pareto.csv' using 15:16 with linespoints lc rgb '#2ca02c' dt 1 lw 1.6 pt 7 ps 0.6 title 'smc_bl front', \
     'pareto.csv' using 17:18 with points lc rgb '#9467bd' dt 1 lw 1.6 pt 5 ps 1.8 title 'tuned_sta', \
     'pareto.csv' using 19:20 with linespoints lc rgb '#9467bd' dt 1 lw 1.6 pt 7 ps 0.6 title 'sta front', \
     'pareto.csv' using 21:22 with points lc rgb '#ff7f0e' dt 1 lw 1.6 pt 5 ps 1.8 title 'tuned_pid', \
     'pareto.csv' using 23:24 with linespoints lc rgb '#ff7f0e' dt 1 lw 1.6 pt 7 ps 0.6 title 'pid front', \
     'pareto.csv' using 25:26 with points lc rgb '#8c564b' dt 1 lw 1.6 pt 5 ps 1.8 title 'tuned_pid_ff', \
     'pareto.csv' using 27:28 with linespoints lc rgb '#8c564b' dt 1 lw 1.6 pt 7 ps 0.6 title 'pid_ff front'
unset multiplot
