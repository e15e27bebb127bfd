// Suite "thermal": the open-clutch drag film, cooling by the lube flow, the heat split between the
// separators and the cores, the surface lead, the oil energy balance - each against its closed form,
// computed here independently in double - and the open clutch a TCU meets every minute.
#include "wc_test.h"

static double walther_eta(double t_C) {
    const double nu = pow(10.0, pow(10.0, 8.472 - 3.326 * log10(t_C + 273.15))) - 0.7;
    return nu * 1e-6 * 850.0;
}

// The drag model of lib/wc_drag.h written out: share phi of the face filled, T = n pi eta w / (2h) [...].
static double drag_ref(double rpm, double eta, double h, double flow_l_min, double fa, double *phi_out) {
    const double ri = 0.064, ro = 0.085, n = 8, rho = 850.0, w = rpm * RPM2RAD;
    const double q = flow_l_min / 60000.0 / n;
    const double qfull = PI_D * rho * w * w * h * h * h * (ro * ro - ri * ri) / (40.0 * eta * log(ro / ri));
    const double phi = (qfull <= q) ? 1.0 : q / qfull;
    const double re2 = ri * ri + phi * (ro * ro - ri * ri);
    *phi_out = phi;
    return n * PI_D * eta * w / (2 * h) * ((re2 * re2 - pow(ri, 4)) + fa * (pow(ro, 4) - re2 * re2));
}

static wc_out_t run_const(wc_clutch_t *c, int steps, double p_kPa, double n1, double n2, double oil) {
    const wc_clutch_in_t in = {(wc_real_t)p_kPa, (wc_real_t)n1, (wc_real_t)n2, (wc_real_t)oil};
    wc_out_t o;
    memset(&o, 0, sizeof o);
    for (int i = 0; i < steps; i++) {
        assert_int_equal(wc_clutch_step(c, &in, &o), WC_OK);
    }
    return o;
}

// The partly filled film in the step, at a speed where the flow no longer fills the gap.
static void drag_film_shrinks_above_the_critical_speed(void **st) {
    (void)st;
    wc_params_t p;
    wc_params_default(&p);
    p.thermal.rings = 0;
    p.oil.temp_C = WC_R(40.0);
    wc_clutch_t c;
    for (int k = 0; k < 3; k++) {
        const double rpm = (double[]){500.0, 2500.0, 5000.0}[k];
        assert_int_equal(wc_clutch_init(&c, &p, WC_R(0.001), NULL), WC_OK);
        const wc_out_t o = run_const(&c, 1, 0.0, rpm, 0.0, 40.0); // first step: the film at the oil's 40 C
        double phi;
        const double td = drag_ref(rpm, walther_eta(40.0), 2e-4, 2.0, 0.02, &phi);
        assert_int_equal(o.state, WC_STATE_OPEN);
        assert_close(o.film_fraction, phi, 50 * TOL_EXACT, 0.0);
        assert_close(o.drag_torque_Nm, td, 50 * TOL_EXACT, 0.0);
        if (k == 0) {
            assert_close(phi, 1.0, 0.0, 0.0);
        } else {
            assert_true(phi < 1.0);
        }
    }
    // The public helper is the same model; a flooded pack is the full-film formula.
    double phi;
    wc_real_t film;
    const double eta = walther_eta(40.0);
    assert_close(wc_open_drag_torque_Nm(&p, (wc_real_t)eta, (wc_real_t)(3000 * RPM2RAD), WC_R(2e-4), &film),
                 drag_ref(3000, eta, 2e-4, 2.0, 0.02, &phi), 50 * TOL_EXACT, 0.0);
    assert_close(film, phi, 50 * TOL_EXACT, 0.0);
    p.oil.flow_l_min = (wc_real_t)WC_FLOODED_L_MIN;
    assert_close(wc_open_drag_torque_Nm(&p, (wc_real_t)eta, (wc_real_t)(3000 * RPM2RAD), WC_R(2e-4), &film),
                 wc_drag_torque_Nm(8, (wc_real_t)eta, (wc_real_t)(3000 * RPM2RAD), WC_R(0.064), WC_R(0.085), WC_R(2e-4)),
                 50 * TOL_EXACT, 0.0);
    assert_close(film, 1.0, 0.0, 0.0);
}

// The gap closes with the stroke: the drag of a pack being filled rises toward the kiss point.
static void drag_rises_as_the_pack_closes(void **st) {
    (void)st;
    wc_params_t p;
    wc_params_default(&p);
    p.thermal.rings = 0;
    p.oil.temp_C = WC_R(40.0);
    p.clutch.fill_flow_l_min = WC_R(0.6); // a slow fill: ~1 s to the kiss point
    wc_clutch_t c;
    assert_int_equal(wc_clutch_init(&c, &p, WC_R(0.001), NULL), WC_OK);
    double prev = 0.0, surf_prev = 40.0;
    for (int n = 1; n <= 900; n++) {
        const wc_clutch_in_t in = {WC_R(700.0), WC_R(1000.0), WC_R(0.0), WC_R(40.0)};
        wc_out_t o;
        assert_int_equal(wc_clutch_step(&c, &in, &o), WC_OK);
        const double surf_start = surf_prev; // the film's temperature comes from the step's start
        surf_prev = o.temp_surface_C;
        assert_int_equal(o.state, WC_STATE_OPEN);
        if (n % 100 == 0) {
            // the gap of the stroke the drag saw: the actuation comes first in the step
            const double x = c.stroke_m;
            const double h = 2e-4 - (2e-4 - 2e-5) * x / 0.0016;
            double phi;
            // Walther at the film temperature here; the step's Reynolds correction agrees to ~1e-4.
            const double t_ref = drag_ref(1000.0, walther_eta(40.0 + 0.5 * (surf_start - 40.0)), h, 2.0, 0.02, &phi);
            assert_close(o.drag_torque_Nm, t_ref, 2e-4, 1e-4);
            assert_true(o.drag_torque_Nm > prev);
            prev = o.drag_torque_Nm;
        }
    }
}

// Drag over 0-6000 rpm for the default pack: it rises, peaks, falls; a narrower gap drags more.
static void drag_rises_peaks_and_falls(void **st) {
    (void)st;
    wc_params_t p;
    wc_params_default(&p);
    for (int t = 0; t < 2; t++) {
        const double oil = t == 0 ? 40.0 : 80.0;
        const wc_real_t eta = (wc_real_t)walther_eta(oil);
        double peak = 0.0, peak_rpm = 0.0;
        for (int rpm = 0; rpm <= 6000; rpm += 50) {
            const double d = wc_open_drag_torque_Nm(&p, eta, (wc_real_t)(rpm * RPM2RAD), p.oil.drag_gap_m, NULL);
            if (d > peak) {
                peak = d;
                peak_rpm = rpm;
            }
        }
        const double at6000 = wc_open_drag_torque_Nm(&p, eta, (wc_real_t)(6000 * RPM2RAD), p.oil.drag_gap_m, NULL);
        print_message("drag at %g C oil: peak %.3f N m at %g rpm, %.3f N m at 6000 rpm (%.0f %%)\n", oil, peak, peak_rpm,
                      at6000, 100 * at6000 / peak);
        assert_true(peak > 0.5 && peak < 15.0);
        assert_true(at6000 < 0.6 * peak);
        assert_true(peak_rpm > 300 && peak_rpm < 3000);
    }
    const wc_real_t eta = (wc_real_t)walther_eta(40.0);
    const wc_real_t w = (wc_real_t)(1000 * RPM2RAD);
    assert_true(wc_open_drag_torque_Nm(&p, eta, w, WC_R(1e-4), NULL) > wc_open_drag_torque_Nm(&p, eta, w, WC_R(2e-4), NULL));
}

// The cooling case of the default pack: lumped, cores decoupled (no lining conduction), no drag,
// the oil at 30 C; *ua receives the closed form's conductance to the oil UA = C_oil (1 - exp(-h A /
// C_oil)) with h = h_W_m2K + h_flow (Q / 1 l/min)^0.8, *c_oil the lube flow's heat capacity rate and
// *cs the separators' heat capacity, all from the default's values.
static void cooling_case(wc_params_t *p, double *ua, double *c_oil, double *cs) {
    wc_params_default(p);
    p->thermal.rings = 0;
    p->thermal.lining_k_W_mK = WC_R(0.0);
    p->oil.drag_gap_m = WC_R(0.0);
    p->oil.temp_C = WC_R(30.0);
    const double h = 100.0 + 150.0 * pow(2.0, 0.8), ha = h * 0.0787;
    *c_oil = 850.0 * 2000.0 * 2.0 / 60000.0;
    *ua = *c_oil * (1.0 - exp(-ha / *c_oil));
    *cs = 0.7 * 480.0;
}

// Cooling: the separators (cores decoupled) cool to the oil with UA = C_oil (1 - exp(-h A / C_oil)),
// h = h_W_m2K + h_flow (Q / 1 l/min)^0.8; backward Euler gives (1 + dt UA / C)^-n exactly. The oil
// leaves warmer by the heat it took over its heat capacity rate.
static void cooling_by_the_lube_flow(void **st) {
    (void)st;
    wc_params_t p;
    double ua, c_oil, cs;
    cooling_case(&p, &ua, &c_oil, &cs);
    p.oil.temp_C = WC_R(130.0); // the pack starts at 130 C, the oil is at 30 C
    const double dt = 0.01;
    wc_clutch_t c;
    assert_int_equal(wc_clutch_init(&c, &p, (wc_real_t)dt, NULL), WC_OK);
    for (int n = 1; n <= 2000; n++) {
        const wc_out_t o = run_const(&c, 1, 0.0, 0.0, 0.0, 30.0);
        if (n % 500 == 0) {
            const double t = 30.0 + 100.0 * pow(1.0 + dt * ua / cs, -n);
            assert_close(o.temp_C, t, 20 * TOL_ACC, 1e-4);
            assert_close(o.heat_to_oil_W, ua * (o.temp_C - 30.0), 50 * TOL_EXACT, 1e-6);
            assert_close(o.oil_out_C, 30.0 + ua * (o.temp_C - 30.0) / c_oil, 50 * TOL_EXACT, 1e-6);
            assert_true(o.oil_out_C <= o.temp_C); // the oil never leaves hotter than the plates
        }
    }
    // More flow cools faster; slip adds convection; no flow: nothing leaves.
    wc_params_t q = p;
    q.oil.flow_l_min = WC_R(5.0);
    wc_clutch_t a, b;
    assert_int_equal(wc_clutch_init(&a, &p, (wc_real_t)dt, NULL), WC_OK);
    assert_int_equal(wc_clutch_init(&b, &q, (wc_real_t)dt, NULL), WC_OK);
    assert_true(run_const(&b, 500, 0.0, 0.0, 0.0, 30.0).temp_C < run_const(&a, 500, 0.0, 0.0, 0.0, 30.0).temp_C);
    q.oil.flow_l_min = WC_R(0.0);
    assert_int_equal(wc_clutch_init(&b, &q, (wc_real_t)dt, NULL), WC_OK);
    const wc_out_t z = run_const(&b, 500, 0.0, 0.0, 0.0, 30.0);
    assert_close(z.temp_C, 130.0, 0.0, 0.0);
    assert_close(z.heat_to_oil_W, 0.0, 0.0, 0.0);
}

// Adiabatic slip with the cores decoupled: the separators get e_s / (e_s + e_l) of the heat, the cores
// the rest; coupled, both end at one temperature holding all of it.
static void heat_split_by_effusivity(void **st) {
    (void)st;
    wc_params_t p;
    wc_params_default(&p); wct_no_fill(&p);
    p.thermal.rings = 0;
    p.friction.model = WC_MU_CONSTANT;
    p.thermal.h_W_m2K = WC_R(0.0);
    p.thermal.h_flow_W_m2K = WC_R(0.0);
    p.thermal.h_slip_W_m2K = WC_R(0.0);
    p.thermal.lining_k_W_mK = WC_R(0.0);
    p.oil.drag_gap_m = WC_R(0.0); // no drag heat in the first (open) steps of the lag
    const double es = sqrt(45.0 * 7850.0 * 480.0), el = 0.0; // lining_k = 0: effusivity 0
    wc_clutch_t c;
    assert_int_equal(wc_clutch_init(&c, &p, WC_R(0.001), NULL), WC_OK);
    wc_out_t o = run_const(&c, 300, 800.0, 1500.0, 0.0, 80.0);
    assert_close((o.temp_C - 80.0) * 0.7 * 480.0, o.energy_total_J * es / (es + el), 10 * TOL_ACC, 1e-3);
    // With the lining's conductivity the split is 96/4 (steel 1.3e4, wet paper ~550 W s^0.5/(m^2 K)).
    p.thermal.lining_k_W_mK = WC_R(0.2);
    p.thermal.lining_thickness_m = WC_R(0.01); // slow exchange: the split shows first
    const double e2 = sqrt(0.2 * 1.5e6);
    assert_close(wc_heat_share_separators(&p.thermal), es / (es + e2), TOL_EXACT, 0.0);
    assert_int_equal(wc_clutch_init(&c, &p, WC_R(0.001), NULL), WC_OK);
    o = run_const(&c, 3, 800.0, 1500.0, 0.0, 80.0); // the lag: the first steps are open
    o = run_const(&c, 1, 800.0, 1500.0, 0.0, 80.0);
    const double e_core = (o.temp_core_C - 80.0) * 0.35 * 480.0, e_sep = (o.temp_C - 80.0) * 0.7 * 480.0;
    assert_close(e_core + e_sep, o.energy_total_J, 10 * TOL_ACC, 1e-3);
    assert_true(e_core / (e_core + e_sep) > 0.5 * (1 - es / (es + e2)) && e_core / (e_core + e_sep) < 0.06);
    // Released, the two masses meet at the temperature of all the heat in both.
    p.thermal.lining_thickness_m = WC_R(0.0005);
    assert_int_equal(wc_clutch_init(&c, &p, WC_R(0.01), NULL), WC_OK);
    o = run_const(&c, 100, 800.0, 1500.0, 0.0, 80.0);
    const double e = o.energy_total_J;
    o = run_const(&c, 6000, 0.0, 0.0, 0.0, 80.0);
    // Float: an exchange step smaller than the resolution of a 92 K rise (7.6e-6 K) is lost, which stops
    // the two 5 mK apart (ulp * m cp / (G dt)); in double they are e^-17 of the start apart.
#ifdef WC_REAL_DOUBLE
    assert_close(o.temp_C, o.temp_core_C, 0.0, 1e-4);
#else
    assert_close(o.temp_C, o.temp_core_C, 0.0, 1e-2);
#endif
    assert_close(o.temp_C - 80.0, e / ((0.7 + 0.35) * 480.0), 10 * TOL_ACC, 1e-3);
}

// The surface leads the bulk by q L / (3 k) once the flux has lasted a few L^2 / (pi^2 alpha), and
// follows that value with the exact first-order response of that time constant.
static void surface_lead_of_a_heated_plate(void **st) {
    (void)st;
    wc_params_t p;
    wc_params_default(&p); wct_no_fill(&p);
    p.thermal.rings = 0;
    p.friction.model = WC_MU_CONSTANT;
    p.clutch.pressure_lag_s = WC_R(0.0);
    p.clutch.spring_force_N = WC_R(0.0);
    const double alpha = 45.0 / (7850.0 * 480.0), half = 0.001, tau = half * half / (PI_D * PI_D * alpha);
    const double area = PI_D * (0.085 * 0.085 - 0.064 * 0.064), dt = 0.0005;
    wc_clutch_t c;
    assert_int_equal(wc_clutch_init(&c, &p, (wc_real_t)dt, NULL), WC_OK);
    const double fs = wc_heat_share_separators(&p.thermal);
    for (int n = 1; n <= 200; n++) {
        const wc_out_t o = run_const(&c, 1, 500.0, 2000.0, 0.0, 80.0);
        const double q = fs * o.heat_W / (8 * area); // flux into the separator faces, constant mu and slip
        const double target = q * half / (3 * 45.0);
        assert_close(o.temp_surface_C - o.temp_C, target * (1.0 - exp(-n * dt / tau)), 20 * TOL_EXACT, 1e-6);
        assert_close(wc_surface_lead_K(&p.thermal, (wc_real_t)q), target, TOL_EXACT, 0.0);
        assert_close(o.temp_max_C, o.temp_surface_C, 0.0, 0.0); // lumped: one surface
    }
}

// The open clutch of a dual-clutch gearbox: default parameters, 3000 rpm slip, 40 and 80 C oil, 600 s.
// The virtual temperature sensor must stay near the oil: no false overheat alarm.
static void open_clutch_stays_near_the_oil(void **st) {
    (void)st;
    for (int t = 0; t < 2; t++) {
        const double oil = t == 0 ? 40.0 : 80.0;
        wc_params_t p;
        wc_params_default(&p);
        p.oil.temp_C = (wc_real_t)oil;
        wc_clutch_t c;
        assert_int_equal(wc_clutch_init(&c, &p, WC_R(0.01), NULL), WC_OK);
        const wc_out_t o = run_const(&c, 60000, 0.0, 3000.0, 0.0, oil);
        print_message("open clutch, 3000 rpm, %g C oil, 600 s: drag %.2f N m, bulk %.2f C, surface %.2f C, "
                      "hottest %.2f C, core %.2f C, oil out %.2f C\n",
                      oil, o.drag_torque_Nm, o.temp_C, o.temp_surface_C, o.temp_max_C, o.temp_core_C, o.oil_out_C);
        assert_true(o.temp_C - oil < 15.0 && o.temp_max_C - oil < 15.0);
        assert_false(o.temp_warn);
        // Steady: everything generated leaves with the oil.
        assert_close(o.heat_to_oil_W, o.heat_W, 1e-3, 1e-3);
        assert_close(o.oil_out_C - oil, o.heat_W / (850.0 * 2000.0 * 2.0 / 60000.0), 1e-3, 1e-4);
    }
}

// A warm start set through wc_clutch_set_temperatures cools as the closed form of a pack that starts
// warm (the same case as cooling_by_the_lube_flow, there set up through oil.temp_C); a refused value
// leaves the state as it was, byte for byte.
static void warm_start_cools_as_the_closed_form(void **st) {
    (void)st;
    wc_params_t p;
    double ua, c_oil, cs;
    cooling_case(&p, &ua, &c_oil, &cs);
    const double dt = 0.01;
    wc_clutch_t c;
    assert_int_equal(wc_clutch_init(&c, &p, (wc_real_t)dt, NULL), WC_OK);
    assert_int_equal(wc_clutch_set_temperatures(&c, WC_R(130.0), WC_R(90.0)), WC_OK);
    assert_close(wc_clutch_temp_bulk_C(&c), 130.0, TOL_EXACT, 0.0);
    for (int n = 1; n <= 1000; n++) {
        const wc_out_t o = run_const(&c, 1, 0.0, 0.0, 0.0, 30.0);
        if (n == 1) {
            assert_close(o.temp_core_C, 90.0, TOL_EXACT, 0.0); // decoupled cores keep theirs
        }
        if (n % 250 == 0) {
            assert_close(o.temp_C, 30.0 + 100.0 * pow(1.0 + dt * ua / cs, -n), 20 * TOL_ACC, 1e-4);
        }
    }
    // Every ring of the radial model at the value set (the lumped-only build has one); refusals change
    // nothing.
    const int rings = WC_MAX_RINGS >= 8 ? 8 : 0;
    p.thermal.rings = rings;
    assert_int_equal(wc_clutch_init(&c, &p, (wc_real_t)dt, NULL), WC_OK);
    assert_int_equal(wc_clutch_set_temperatures(&c, WC_R(150.0), WC_R(150.0)), WC_OK);
    for (int i = 0; i < (rings > 0 ? rings : 1); i++) {
        assert_close(wc_clutch_ring_temp_C(&c, i, false), 150.0, TOL_EXACT, 0.0);
        assert_close(wc_clutch_ring_temp_C(&c, i, true), 150.0, TOL_EXACT, 0.0);
    }
    const wc_clutch_t before = c;
    assert_int_equal(wc_clutch_set_temperatures(&c, (wc_real_t)NAN, WC_R(100.0)), WC_ERR_NONFINITE);
    assert_int_equal(wc_clutch_set_temperatures(&c, WC_R(100.0), (wc_real_t)INFINITY), WC_ERR_NONFINITE);
    assert_int_equal(wc_clutch_set_temperatures(&c, WC_R(300.5), WC_R(100.0)), WC_ERR_RANGE);
    assert_int_equal(wc_clutch_set_temperatures(&c, WC_R(100.0), WC_R(-41.0)), WC_ERR_RANGE);
    assert_memory_equal(&before, &c, sizeof c);
    assert_int_equal(wc_clutch_set_temperatures(NULL, WC_R(100.0), WC_R(100.0)), WC_ERR_NULL);
    wc_clutch_t fresh;
    memset(&fresh, 0, sizeof fresh);
    assert_int_equal(wc_clutch_set_temperatures(&fresh, WC_R(100.0), WC_R(100.0)), WC_ERR_NOT_INIT);
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(drag_film_shrinks_above_the_critical_speed),
        cmocka_unit_test(drag_rises_peaks_and_falls),
        cmocka_unit_test(drag_rises_as_the_pack_closes),
        cmocka_unit_test(cooling_by_the_lube_flow),
        cmocka_unit_test(warm_start_cools_as_the_closed_form),
        cmocka_unit_test(heat_split_by_effusivity),
        cmocka_unit_test(surface_lead_of_a_heated_plate),
        cmocka_unit_test(open_clutch_stays_near_the_oil),
    };
    return cmocka_run_group_tests_name("thermal (" WCT_PRECISION ")", tests, NULL, NULL);
}
