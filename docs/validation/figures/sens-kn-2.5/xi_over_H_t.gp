# xi_over_H_t.svg, written by runout plot. Redraw: gnuplot xi_over_H_t.gp
set terminal svg size 900,650 enhanced font 'Sans,12' background rgb 'white'
set encoding utf8
set output 'xi_over_H_t.svg'
set key left top
set grid
set logscale xy
set xlabel 'α_{eff} - α_{c∞}'
set ylabel 'ξ / H_t'
set title 'Displacement correlation length'
plot 'xi_over_H_t.dat' index 0 using 1:2 with points pt 7 title 'points', 'xi_over_H_t.dat' index 0 using 1:2:4 with yerrorbars pt 7 lc 1 notitle, 0.0774818 * x**(0.857696) title sprintf('fit: ζ = %.2f', -0.857696)
