set terminal pngcairo size 900,600 font ",10"
set output 'near_rate_staleness.png'
set logscale y
set xrange [0:132]
set format y "10^{%L}"
set grid
set key left top noenhanced
set xlabel "age (steps of 2.0 us since the refresh)"
set ylabel "RMS relative force error against the direct sum"
plot 'near_rate_staleness.every_16.dat' u 1:2 w lp pt 7 ps 0.6 t "near zone every 16 steps, held in between", 'near_rate_staleness.every_16_rate.dat' u 1:2 w lp pt 7 ps 0.6 t "near zone every 16 steps, with its rate (near_rate) in between", 'near_rate_staleness.every_32_rate.dat' u 1:2 w lp pt 7 ps 0.6 t "near zone every 32 steps, with its rate (near_rate) in between", 'near_rate_staleness.every_64_rate.dat' u 1:2 w lp pt 7 ps 0.6 t "near zone every 64 steps, with its rate (near_rate) in between", \
     1e-2 w l dt 2 lc rgb "black" t "tolerance", 1e-3 w l dt 3 lc rgb "gray40" t "bound right after a refresh"
