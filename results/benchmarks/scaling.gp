# One robust-objective evaluation at the published INTSMC gains (medians of paired runs)
# Written by smctune report; re-render with `gnuplot scaling.gp`.
if (!exists("format")) format = 'png'
if (!exists("outfile")) outfile = 'scaling' . '.' . format
if (format eq 'svg') {
  set terminal svg noenhanced size 1100,570 font 'sans,10' background '#ffffff'
} else {
  set terminal pngcairo noenhanced size 1100,570 font 'sans,10'
}
set output outfile
set datafile separator ','
set grid
set key outside right top vertical spacing 1.1 font ',9'
set multiplot layout 2,1 title 'One robust-objective evaluation at the published INTSMC gains (medians of paired runs)' font ',12' margins 0.10,0.76,0.0789474,0.912281 spacing 0.08,0.0964912
set xlabel 'members of the set'
set ylabel 'wall time per member (ms)'
unset logscale y
set logscale x
set xrange [*:*]
plot 'scaling.csv' using 1:2 with linespoints lc rgb '#1f77b4' dt 1 lw 1.5 pt 7 ps 0.6 title 'robot_2dof, 1 thread, CPU 0', \
     'scaling.csv' using 1:3 with linespoints lc rgb '#1f77b4' dt 3 lw 1.5 pt 7 ps 0.6 title 'robot_2dof, 1 thread, CPU 1', \
     'scaling.csv' using 1:4 with linespoints lc rgb '#1f77b4' dt 2 lw 1.5 pt 7 ps 0.6 title 'robot_2dof, 2 threads', \
     'scaling.csv' using 1:6 with linespoints lc rgb '#d62728' dt 1 lw 1.5 pt 7 ps 0.6 title 'hydraulic_axis, 1 thread, CPU 0', \
     'scaling.csv' using 1:7 with linespoints lc rgb '#d62728' dt 3 lw 1.5 pt 7 ps 0.6 title 'hydraulic_axis, 1 thread, CPU 1', \
     'scaling.csv' using 1:8 with linespoints lc rgb '#d62728' dt 2 lw 1.5 pt 7 ps 0.6 title 'hydraulic_axis, 2 threads'
set key outside right top vertical spacing 1.1 font ',9'
set xlabel 'members of the set'
set ylabel '2 x parallel efficiency (speed-up on equal CPUs)'
unset logscale y
set logscale x
set xrange [*:*]
plot 'scaling.csv' using 1:5 with linespoints lc rgb '#1f77b4' dt 1 lw 1.5 pt 7 ps 0.6 title 'robot_2dof', \
     'scaling.csv' using 1:9 with linespoints lc rgb '#d62728' dt 1 lw 1.5 pt 7 ps 0.6 title 'hydraulic_axis'
unset multiplot
