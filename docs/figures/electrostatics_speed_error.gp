set terminal pngcairo size 1200,650 font ',10'
set output 'electrostatics_speed_error.png'
set title 'Electrostatics, 1000-grain agitated bed: time per step against RMS force error (direct sum: 0.664 s per evaluation)'
set xlabel 'time per step (s, CPU of the main thread)'
set ylabel 'RMS relative force error against the direct sum'
set logscale xy
set grid
set key outside right title 'circle: right after a refresh; triangle: largest sampled' left
set xrange [1e-3:1e-2]
set yrange [1e-4:3e-2]
set arrow from graph 0, first 1e-2 to graph 1, first 1e-2 nohead dt 2 lc rgb 'red'
set label 'default tolerance 1e-2' at graph 0.02, first 1.2e-2 tc rgb 'red'
set arrow from graph 0, first 1e-3 to graph 1, first 1e-3 nohead dt 3 lc rgb 'gray40'
set label '1e-3 right after a refresh' at graph 0.02, first 1.2e-3 tc rgb 'gray40'
plot 'electrostatics_speed_error.dat' every ::0::0 using 2:3 with points pt 7 ps 1.4 lc rgb '#1b9e77' title 'grain multipoles only, near every 8', \
     '' every ::0::0 using 2:4 with points pt 9 ps 1.4 lc rgb '#1b9e77' notitle, \
     'electrostatics_speed_error.dat' every ::1::1 using 2:3 with points pt 7 ps 1.4 lc rgb '#d95f02' title 'default (1 thread)', \
     '' every ::1::1 using 2:4 with points pt 9 ps 1.4 lc rgb '#d95f02' notitle, \
     'electrostatics_speed_error.dat' every ::2::2 using 2:3 with points pt 7 ps 1.4 lc rgb '#7570b3' title 'default (2 threads)', \
     '' every ::2::2 using 2:4 with points pt 9 ps 1.4 lc rgb '#7570b3' notitle, \
     'electrostatics_speed_error.dat' every ::3::3 using 2:3 with points pt 7 ps 1.4 lc rgb '#e7298a' title 'target dipole only', \
     '' every ::3::3 using 2:4 with points pt 9 ps 1.4 lc rgb '#e7298a' notitle, \
     'electrostatics_speed_error.dat' every ::4::4 using 2:3 with points pt 7 ps 1.4 lc rgb '#66a61e' title 'previous default (theta 0.3, dipole)', \
     '' every ::4::4 using 2:4 with points pt 9 ps 1.4 lc rgb '#66a61e' notitle, \
     'electrostatics_speed_error.dat' every ::5::5 using 2:3 with points pt 7 ps 1.4 lc rgb '#e6ab02' title 'theta 0.3', \
     '' every ::5::5 using 2:4 with points pt 9 ps 1.4 lc rgb '#e6ab02' notitle, \
     'electrostatics_speed_error.dat' every ::6::6 using 2:3 with points pt 7 ps 1.4 lc rgb '#a6761d' title 'theta 0.15', \
     '' every ::6::6 using 2:4 with points pt 9 ps 1.4 lc rgb '#a6761d' notitle, \
     'electrostatics_speed_error.dat' every ::7::7 using 2:3 with points pt 7 ps 1.4 lc rgb '#666666' title 'near held', \
     '' every ::7::7 using 2:4 with points pt 9 ps 1.4 lc rgb '#666666' notitle, \
     'electrostatics_speed_error.dat' every ::8::8 using 2:3 with points pt 7 ps 1.4 lc rgb '#1f78b4' title 'near every 64', \
     '' every ::8::8 using 2:4 with points pt 9 ps 1.4 lc rgb '#1f78b4' notitle, \
     'electrostatics_speed_error.dat' every ::9::9 using 2:3 with points pt 7 ps 1.4 lc rgb '#b2df8a' title 'near every 16', \
     '' every ::9::9 using 2:4 with points pt 9 ps 1.4 lc rgb '#b2df8a' notitle, \
     'electrostatics_speed_error.dat' every ::10::10 using 2:3 with points pt 7 ps 1.4 lc rgb '#fb9a99' title 'refresh forced at 0.4 R', \
     '' every ::10::10 using 2:4 with points pt 9 ps 1.4 lc rgb '#fb9a99' notitle, \
     'electrostatics_speed_error.dat' every ::11::11 using 2:3 with points pt 7 ps 1.4 lc rgb '#000000' title 'near zone 4 D', \
     '' every ::11::11 using 2:4 with points pt 9 ps 1.4 lc rgb '#000000' notitle, \
     'electrostatics_speed_error.dat' every ::12::12 using 2:3 with points pt 7 ps 1.4 lc rgb '#cab2d6' title 'finest cells 1.25 D', \
     '' every ::12::12 using 2:4 with points pt 9 ps 1.4 lc rgb '#cab2d6' notitle
