# Tracking errors e = y - y_d and derivatives — hydraulic_axis, regulation (nominal member)
# Written by smctune report; re-render with `gnuplot regulation_errors.gp`.
if (!exists("format")) format = 'png'
if (!exists("outfile")) outfile = 'regulation_errors' . '.' . format
if (format eq 'svg') {
  set terminal svg noenhanced size 900,830 font 'sans,11' background '#ffffff'
} else {
  set terminal pngcairo noenhanced size 900,830 font 'sans,11'
}
set output outfile
set datafile separator ','
set grid
set key outside right top vertical spacing 1.1 font ',11'
set multiplot layout 3,1 title 'Tracking errors e = y - y_d and derivatives — hydraulic_axis, regulation (nominal member)' font ',13' margins 0.10,0.76,0.0698795,0.939759 spacing 0.08,0.0662651
set xlabel 'time (s)'
set ylabel 'e_x_p (m)'
unset logscale y
set xrange [*:*]
plot 'regulation_errors.csv' using 1:2 with lines lc rgb '#1f77b4' dt 2 lw 1.3 title 'published_intsmc', \
     'regulation_errors.csv' using 1:3 with lines lc rgb '#d62728' dt 2 lw 1.3 title 'published_ntsmc', \
     'regulation_errors.csv' using 1:4 with lines lc rgb '#1f77b4' dt 1 lw 1.6 title 'tuned_intsmc', \
     'regulation_errors.csv' using 1:5 with lines lc rgb '#d62728' dt 1 lw 1.6 title 'tuned_ntsmc', \
     'regulation_errors.csv' using 1:6 with lines lc rgb '#2ca02c' dt 1 lw 1.6 title 'tuned_smc_bl', \
     'regulation_errors.csv' using 1:7 with lines lc rgb '#9467bd' dt 1 lw 1.6 title 'tuned_sta', \
     'regulation_errors.csv' using 1:8 with lines lc rgb '#ff7f0e' dt 1 lw 1.6 title 'tuned_pid', \
     'regulation_errors.csv' using 1:9 with lines lc rgb '#8c564b' dt 1 lw 1.6 title 'tuned_pid_ff'
unset key
set xlabel 'time (s)'
set ylabel 'de_x_p (m/s)'
unset logscale y
set xrange [*:*]
plot 'regulation_errors.csv' using 1:10 with lines lc rgb '#1f77b4' dt 2 lw 1.3 title 'published_intsmc', \
     'regulation_errors.csv' using 1:11 with lines lc rgb '#d62728' dt 2 lw 1.3 title 'published_ntsmc', \
     'regulation_errors.csv' using 1:12 with lines lc rgb '#1f77b4' dt 1 lw 1.6 title 'tuned_intsmc', \
     'regulation_errors.csv' using 1:13 with lines lc rgb '#d62728' dt 1 lw 1.6 title 'tuned_ntsmc', \
     'regulation_errors.csv' using 1:14 with lines lc rgb '#2ca02c' dt 1 lw 1.6 title 'tuned_smc_bl', \
     'regulation_errors.csv' using 1:15 with lines lc rgb '#9467bd' dt 1 lw 1.6 title 'tuned_sta', \
     'regulation_errors.csv' using 1:16 with lines lc rgb '#ff7f0e' dt 1 lw 1.6 title 'tuned_pid', \
     'regulation_errors.csv' using 1:17 with lines lc rgb '#8c564b' dt 1 lw 1.6 title 'tuned_pid_ff'
unset key
set xlabel 'time (s)'
set ylabel 'dde_x_p (m/s^2)'
unset logscale y
set xrange [*:*]
plot 'regulation_errors.csv' using 1:18 with lines lc rgb '#1f77b4' dt 2 lw 1.3 title 'published_intsmc', \
     'regulation_errors.csv' using 1:19 with lines lc rgb '#d62728' dt 2 lw 1.3 title 'published_ntsmc', \
     'regulation_errors.csv' using 1:20 with lines lc rgb '#1f77b4' dt 1 lw 1.6 title 'tuned_intsmc', \
     'regulation_errors.csv' using 1:21 with lines lc rgb '#d62728' dt 1 lw 1.6 title 'tuned_ntsmc', \
     'regulation_errors.csv' using 1:22 with lines lc rgb '#2ca02c' dt 1 lw 1.6 title 'tuned_smc_bl', \
     'regulation_errors.csv' using 1:23 with lines lc rgb '#9467bd' dt 1 lw 1.6 title 'tuned_sta', \
     'regulation_errors.csv' using 1:24 with lines lc rgb '#ff7f0e' dt 1 lw 1.6 title 'tuned_pid', \
     'regulation_errors.csv' using 1:25 with lines lc rgb '#8c564b' dt 1 lw 1.6 title 'tuned_pid_ff'
unset multiplot
