# runout_vs_alpha_eff.svg, written by runout plot. Redraw: gnuplot runout_vs_alpha_eff.gp
set terminal svg size 900,650 enhanced font 'Sans,12' background rgb 'white'
set encoding utf8
set output 'runout_vs_alpha_eff.svg'
set key left top
set grid
set logscale xy
set xlabel 'α_{eff} = α (μ_w + 2 μ_p)^{-1/2}'
set ylabel 'R = (R_∞ - R_i) / R_i'
set title 'Run-out against effective aspect ratio'
plot 'runout_vs_alpha_eff.dat' index 0 using 1:2 with points pt 5 lc 1 title 'R_i/d = 2.5', 'runout_vs_alpha_eff.dat' index 1 using 1:2 with lines lc 1 title sprintf('fit: α_c = %.2f, R_c = %.2f', 5.5831, 4.33414)
