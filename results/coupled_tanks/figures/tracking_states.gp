# Physical states of the true plant — coupled_tanks, tracking (nominal member)
# Written by smctune report; re-render with `gnuplot tracking_states.gp`.
if (!exists("format")) format = 'png'
if (!exists("outfile")) outfile = 'tracking_states' . '.' . format
if (format eq 'svg') {
  set terminal svg noenhanced size 900,570 font 'sans,11' background '#ffffff'
} else {
  set terminal pngcairo noenhanced size 900,570 font 'sans,11'
}
set output outfile
set datafile separator ','
set grid
set key outside right top vertical spacing 1.1 font ',11'
set multiplot layout 2,1 title 'Physical states of the true plant — coupled_tanks, tracking (nominal member)' font ',13' margins 0.10,0.76,0.101754,0.912281 spacing 0.08,0.0964912
set xlabel 'time (s)'
set ylabel 'h1 (m)'
unset logscale y
set xrange [*:*]
plot 'tracking_states.csv' using 1:2 with lines lc rgb '#1f77b4' dt 2 lw 1.3 title 'published_intsmc', \
     'tracking_states.csv' using 1:3 with lines lc rgb '#d62728' dt 2 lw 1.3 title 'published_ntsmc', \
     'tracking_states.csv' using 1:4 with lines lc rgb '#1f77b4' dt 1 lw 1.6 title 'tuned_intsmc', \
     'tracking_states.csv' using 1:5 with lines lc rgb '#d62728' dt 1 lw 1.6 title 'tuned_ntsmc'
unset key
set xlabel 'time (s)'
set ylabel 'h2 (m)'
unset logscale y
set xrange [*:*]
plot 'tracking_states.csv' using 1:6 with lines lc rgb '#1f77b4' dt 2 lw 1.3 title 'published_intsmc', \
     'tracking_states.csv' using 1:7 with lines lc rgb '#d62728' dt 2 lw 1.3 title 'published_ntsmc', \
     'tracking_states.csv' using 1:8 with lines lc rgb '#1f77b4' dt 1 lw 1.6 title 'tuned_intsmc', \
     'tracking_states.csv' using 1:9 with lines lc rgb '#d62728' dt 1 lw 1.6 title 'tuned_ntsmc'
unset multiplot
