# Physical states of the true plant — maglev, tracking (nominal member)
# Written by smctune report; re-render with `gnuplot tracking_states.gp`.
if (!exists("format")) format = 'png'
if (!exists("outfile")) outfile = 'tracking_states' . '.' . format
if (format eq 'svg') {
  set terminal svg noenhanced size 900,830 font 'sans,11' background '#ffffff'
} else {
  set terminal pngcairo noenhanced size 900,830 font 'sans,11'
}
set output outfile
set datafile separator ','
set grid
set key outside right top vertical spacing 1.1 font ',11'
set multiplot layout 3,1 title 'Physical states of the true plant — maglev, tracking (nominal member)' font ',13' margins 0.10,0.76,0.0698795,0.939759 spacing 0.08,0.0662651
set xlabel 'time (s)'
set ylabel 'x (m)'
unset logscale y
set xrange [*:*]
plot 'tracking_states.csv' using 1:2 with lines lc rgb '#1f77b4' dt 2 lw 1.3 title 'published_intsmc', \
     'tracking_states.csv' using 1:3 with lines lc rgb '#d62728' dt 2 lw 1.3 title 'published_ntsmc', \
     'tracking_states.csv' using 1:4 with lines lc rgb '#1f77b4' dt 1 lw 1.6 title 'tuned_intsmc', \
     'tracking_states.csv' using 1:5 with lines lc rgb '#d62728' dt 1 lw 1.6 title 'tuned_ntsmc'
unset key
set xlabel 'time (s)'
set ylabel 'v (m/s)'
unset logscale y
set xrange [*:*]
plot 'tracking_states.csv' using 1:6 with lines lc rgb '#1f77b4' dt 2 lw 1.3 title 'published_intsmc', \
     'tracking_states.csv' using 1:7 with lines lc rgb '#d62728' dt 2 lw 1.3 title 'published_ntsmc', \
     'tracking_states.csv' using 1:8 with lines lc rgb '#1f77b4' dt 1 lw 1.6 title 'tuned_intsmc', \
     'tracking_states.csv' using 1:9 with lines lc rgb '#d62728' dt 1 lw 1.6 title 'tuned_ntsmc'
unset key
set xlabel 'time (s)'
set ylabel 'i (A)'
unset logscale y
set xrange [*:*]
plot 'tracking_states.csv' using 1:10 with lines lc rgb '#1f77b4' dt 2 lw 1.3 title 'published_intsmc', \
     'tracking_states.csv' using 1:11 with lines lc rgb '#d62728' dt 2 lw 1.3 title 'published_ntsmc', \
     'tracking_states.csv' using 1:12 with lines lc rgb '#1f77b4' dt 1 lw 1.6 title 'tuned_intsmc', \
     'tracking_states.csv' using 1:13 with lines lc rgb '#d62728' dt 1 lw 1.6 title 'tuned_ntsmc'
unset multiplot
