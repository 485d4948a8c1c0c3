set terminal pngcairo size 900,600 font ",10"
set output 'far_staleness.png'
set logscale xy
set format y "10^{%L}"
set grid
set key right bottom noenhanced
set xrange [6:320]
set xlabel "age (steps of 2.0 us since the refresh)"
set ylabel "RMS relative force error against the direct sum"
plot 'far_staleness.as_run.dat' u 1:2 w lp pt 7 ps 0.6 t "far cache held (charges change)", 'far_staleness.frozen_q.dat' u 1:2 w lp pt 7 ps 0.6 t "far cache held, charges frozen", 'far_staleness.frozen_q_chi0.dat' u 1:2 w lp pt 7 ps 0.6 t "far cache held, charges frozen, chi_e = 0", 'far_staleness.rate.dat' u 1:2 w lp pt 7 ps 0.6 t "far cache with its rate (far_rate)", 'far_staleness.held.dat' u 1:2 w lp pt 7 ps 0.6 t "far cache with its rate, near zone held too", 'far_staleness.held_inner_1.25.dat' u 1:2 w lp pt 7 ps 0.6 t "far cache with its rate, near zone held, inner zone 1.25 D", \
     1e-2 w l dt 2 lc rgb "black" t "tolerance", 1e-3 w l dt 3 lc rgb "gray40" t "bound right after a refresh"
