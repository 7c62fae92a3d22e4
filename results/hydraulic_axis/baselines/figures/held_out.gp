# Held-out cases: distribution of the score (failed runs omitted)
# Written by smctune report; re-render with `gnuplot held_out.gp`.
if (!exists("format")) format = 'png'
if (!exists("outfile")) outfile = 'held_out' . '.' . format
if (format eq 'svg') {
  set terminal svg noenhanced size 900,570 font 'sans,11' background '#ffffff'
} else {
  set terminal pngcairo noenhanced size 900,570 font 'sans,11'
}
set output outfile
set datafile separator ','
set grid
set key outside right top vertical spacing 1.1 font ',11'
set multiplot layout 2,1 title 'Held-out cases: distribution of the score (failed runs omitted)' font ',13' margins 0.10,0.76,0.101754,0.912281 spacing 0.08,0.0964912
set xlabel 'score J (1 = published INTSMC on the nominal tracking case)'
set ylabel 'fraction of tracking cases <= J'
unset logscale y
set xrange [*:*]
plot 'held_out.csv' using 2:1 with steps lc rgb '#1f77b4' dt 2 lw 1.3 title 'published_intsmc', \
     'held_out.csv' using 3:1 with steps lc rgb '#d62728' dt 2 lw 1.3 title 'published_ntsmc', \
     'held_out.csv' using 4:1 with steps lc rgb '#1f77b4' dt 1 lw 1.6 title 'tuned_intsmc', \
     'held_out.csv' using 5:1 with steps lc rgb '#d62728' dt 1 lw 1.6 title 'tuned_ntsmc', \
     'held_out.csv' using 6:1 with steps lc rgb '#2ca02c' dt 1 lw 1.6 title 'tuned_smc_bl', \
     'held_out.csv' using 7:1 with steps lc rgb '#9467bd' dt 1 lw 1.6 title 'tuned_sta', \
     'held_out.csv' using 8:1 with steps lc rgb '#ff7f0e' dt 1 lw 1.6 title 'tuned_pid', \
     'held_out.csv' using 9:1 with steps lc rgb '#8c564b' dt 1 lw 1.6 title 'tuned_pid_ff'
unset key
set xlabel 'score J (1 = published INTSMC on the nominal regulation case)'
set ylabel 'fraction of regulation cases <= J'
unset logscale y
set xrange [*:*]
plot 'held_out.csv' using 11:10 with steps lc rgb '#1f77b4' dt 2 lw 1.3 title 'published_intsmc', \
     'held_out.csv' using 12:10 with steps lc rgb '#d62728' dt 2 lw 1.3 title 'published_ntsmc', \
     'held_out.csv' using 13:10 with steps lc rgb '#1f77b4' dt 1 lw 1.6 title 'tuned_intsmc', \
     'held_out.csv' using 14:10 with steps lc rgb '#d62728' dt 1 lw 1.6 title 'tuned_ntsmc', \
     'held_out.csv' using 15:10 with steps lc rgb '#2ca02c' dt 1 lw 1.6 title 'tuned_smc_bl', \
     'held_out.csv' using 16:10 with steps lc rgb '#9467bd' dt 1 lw 1.6 title 'tuned_sta', \
     'held_out.csv' using 17:10 with steps lc rgb '#ff7f0e' dt 1 lw 1.6 title 'tuned_pid', \
     'held_out.csv' using 18:10 with steps lc rgb '#8c564b' dt 1 lw 1.6 title 'tuned_pid_ff'
unset multiplot
