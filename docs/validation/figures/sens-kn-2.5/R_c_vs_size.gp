# R_c_vs_size.svg, written by runout plot. Redraw: gnuplot R_c_vs_size.gp
set terminal svg size 900,650 enhanced font 'Sans,12' background rgb 'white'
set encoding utf8
set output 'R_c_vs_size.svg'
set key left top
set grid
set logscale x
set xrange [1.5:40]
set xlabel 'R_i / d'
set ylabel 'R_c'
set title 'Transition point against column size'
plot 'R_c_vs_size.dat' index 0 using 1:2:3 with yerrorbars pt 7 title 'this sweep (± bootstrap over replicates)', 0.732 + 5.4 * x**(-0.3) dt 2 title 'paper: 0.732 + 5.4 (R_i/d)^{-0.3}'
