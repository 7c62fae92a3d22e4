# Sliding variables (sigma of INTSMC, s of NTSMC) — hydraulic_axis, tracking (nominal member)
# Written by smctune report; re-render with `gnuplot tracking_sliding.gp`.
if (!exists("format")) format = 'png'
if (!exists("outfile")) outfile = 'tracking_sliding' . '.' . format
if (format eq 'svg') {
  set terminal svg noenhanced size 900,420 font 'sans,11' background '#ffffff'
} else {
  set terminal pngcairo noenhanced size 900,420 font 'sans,11'
}
set output outfile
set datafile separator ','
set grid
set key outside right top vertical spacing 1.1 font ',11'
set multiplot layout 1,1 title 'Sliding variables (sigma of INTSMC, s of NTSMC) — hydraulic_axis, tracking (nominal member)' font ',13' margins 0.10,0.76,0.138095,0.880952 spacing 0.08,0.130952
set xlabel 'time (s)'
set ylabel 'sliding variable of x_p'
unset logscale y
set xrange [*:*]
plot 'tracking_sliding.csv' using 1:2 with lines lc rgb '#1f77b4' dt 2 lw 1.3 title 'published_intsmc (m/s)', \
     'tracking_sliding.csv' using 1:3 with lines lc rgb '#d62728' dt 2 lw 1.3 title 'published_ntsmc (m/s)', \
     'tracking_sliding.csv' using 1:4 with lines lc rgb '#1f77b4' dt 1 lw 1.6 title 'tuned_intsmc (m/s)', \
     'tracking_sliding.csv' using 1:5 with lines lc rgb '#d62728' dt 1 lw 1.6 title 'tuned_ntsmc (m/s)', \
     'tracking_sliding.csv' using 1:6 with lines lc rgb '#2ca02c' dt 1 lw 1.6 title 'tuned_smc_bl (m/s^2)', \
     'tracking_sliding.csv' using 1:7 with lines lc rgb '#9467bd' dt 1 lw 1.6 title 'tuned_sta (m/s^2)', \
     'tracking_sliding.csv' using 1:8 with lines lc rgb '#ff7f0e' dt 1 lw 1.6 title 'tuned_pid (m)', \
     'tracking_sliding.csv' using 1:9 with lines lc rgb '#8c564b' dt 1 lw 1.6 title 'tuned_pid_ff (m)'
unset multiplot
