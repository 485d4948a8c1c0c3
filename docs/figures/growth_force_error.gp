set terminal pngcairo size 900,900 font ",10"
set output 'growth_force_error.png'
set multiplot layout 3,1
set logscale y
set format y "10^{%L}"
set grid
set key left top
set ylabel "RMS relative force error"
plot 'growth_force_error.dat' u 1:2 w lp pt 7 ps 0.6 t "just before a refresh", \
     'growth_force_error.dat' u 1:4 w p pt 6 ps 0.6 t "  near zone fresh, far cache stale", \
     'growth_force_error.dat' u 1:5 w p pt 4 ps 0.6 t "  held near forces", \
     'growth_force_error.dat' u 1:3 w lp pt 5 ps 0.5 t "right after", \
     0.01 w l dt 2 lc rgb "black" t "tolerance"
set ylabel "interval (steps)"
set format y "%g"
plot 'growth_force_error.dat' u 1:6 w steps lw 2 t "far refresh", 'growth_force_error.dat' u 1:7 w steps lw 2 t "near evaluation"
set ylabel "sum |q| (C)"
set xlabel "t (s)"
set format y "10^{%L}"
plot 'growth_force_error.dat' u 1:8 w lp pt 7 ps 0.5 t "sum of |domain charge|"
unset multiplot
