# alpha_c_vs_size.svg, written by runout plot. Redraw: gnuplot alpha_c_vs_size.gp
set terminal svg size 900,650 enhanced font 'Sans,12' background rgb 'white'
set encoding utf8
set output 'alpha_c_vs_size.svg'
set key left top
set grid
set logscale x
set xrange [1.5:40]
set xlabel 'R_i / d'
set ylabel 'α_c'
set title 'Transition point against column size'
plot 'alpha_c_vs_size.dat' index 0 using 1:2:3 with yerrorbars pt 7 title 'this sweep (± bootstrap over replicates)', 0.2 + 16 * x**(-0.75) dt 2 title 'paper: 0.2 + 16 (R_i/d)^{-0.75}'
