# runout_vs_alpha.svg, written by runout plot. Redraw: gnuplot runout_vs_alpha.gp
set terminal svg size 900,650 enhanced font 'Sans,12' background rgb 'white'
set encoding utf8
set output 'runout_vs_alpha.svg'
set key left top
set grid
set logscale xy
set xlabel 'α = H_i / R_i'
set ylabel 'R'
set title 'Run-out against aspect ratio'
plot 'runout_vs_alpha.dat' index 0 using 1:2 with linespoints pt 5 lc 1 title 'R_i/d = 5, μ_p = 0.2', 'runout_vs_alpha.dat' index 1 using 1:2 with linespoints pt 7 lc 2 title 'R_i/d = 5, μ_p = 0.4', 'runout_vs_alpha.dat' index 2 using 1:2 with linespoints pt 9 lc 3 title 'R_i/d = 5, μ_p = 0.6'
