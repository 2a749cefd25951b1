# scaling_collapse.svg, written by runout plot. Redraw: gnuplot scaling_collapse.gp
set terminal svg size 900,650 enhanced font 'Sans,12' background rgb 'white'
set encoding utf8
set output 'scaling_collapse.svg'
set key left top
set grid
set logscale xy
set xlabel '(α_{eff} - 0.2) (R_i/d)^{1/ν}'
set ylabel 'R (R_i/d)^{β_1/ν}'
set title sprintf('Finite-size scaling: ν = %.2f, β_1 = %.2f', 2.43758, 0.481029)
plot 'scaling_collapse.dat' index 0 using 1:2 with points pt 5 title 'R_i/d = 2.5', 'scaling_collapse.dat' index 1 using 1:2 with points pt 7 title 'R_i/d = 5', 'scaling_collapse.dat' index 2 using 1:2 with points pt 9 title 'R_i/d = 7.5'
